cmake_minimum_required(VERSION 3.25)
project(bearingless_commissioning VERSION 0.1.0 LANGUAGES C CXX)

# SLICOT (Fortran) is linked with its runtime explicitly: see rt/design.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(BC_BUILD_BENCHMARKS "Build the Google Benchmark binaries" ON)
option(BC_UNIT_TESTS_ONLY "Build only the unit tests (used by the sanitizer build)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Boost 1.81 EXACT REQUIRED)
find_package(GTest REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(LAPACK REQUIRED)
find_library(SLICOT_LIBRARY NAMES slicot REQUIRED)

include(cmake/ProjectOptions.cmake)

enable_testing()

add_subdirectory(config/loader)
add_subdirectory(rt)
add_subdirectory(db)
if(NOT BC_UNIT_TESTS_ONLY)
  add_subdirectory(server)
  add_subdirectory(tools)
endif()
add_subdirectory(tests)
