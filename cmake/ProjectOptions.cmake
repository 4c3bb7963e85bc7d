# Warning and sanitizer flags applied to project targets only (never to third-party code).
add_library(bc_project_options INTERFACE)
target_compile_options(bc_project_options INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Werror -Wpedantic>)
target_include_directories(bc_project_options INTERFACE ${PROJECT_SOURCE_DIR})
if(BC_SANITIZE)
  target_compile_options(bc_project_options INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(bc_project_options INTERFACE -fsanitize=address,undefined)
endif()

# Clean-build speed (the CI and the README's commands build from scratch on two cores):
#  - BC_FAST_BUILD compiles the code off the realtime path (server, db, cfg, tools, tests) as unity
#    translation units of a few files each, at -O2: Eigen, GoogleTest and nlohmann/json are then
#    parsed, and their templates instantiated, once per batch instead of once per file, and GCC's
#    -O3 work is spent only where speed is a requirement.
#    The realtime code (rt/) keeps the build type's flags (-O3 in Release), one translation unit per
#    file: merged units change GCC's inlining, and the closed loop on the twin measured ~940 ns per
#    cycle at -O2 and ~610 ns as -O3 unity units, against ~490 ns as separate -O3 files
#    (docs/build.md). The sanitizer build merges rt/ too; its speed is not measured.
#  - BC_PRECOMPILED_HEADERS precompiles GoogleTest + Eigen once and reuses that for every test binary.
# Both are off by default so an edit-compile cycle touches only the file edited; scripts/ turn them on.
option(BC_FAST_BUILD "Unity translation units and -O2 for code off the realtime path (faster clean builds)" OFF)
option(BC_PRECOMPILED_HEADERS "Precompiled GoogleTest/Eigen header for the test binaries" OFF)
set(BC_UNITY_BATCH_SIZE 8 CACHE STRING "Source files per unity translation unit")

function(bc_speed_up_build name)
  if(NOT BC_FAST_BUILD)
    return()
  endif()
  get_target_property(source_dir ${name} SOURCE_DIR)
  if(NOT BC_SANITIZE AND source_dir MATCHES "^${PROJECT_SOURCE_DIR}/rt(/|$)")
    return()
  endif()
  set_target_properties(${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${BC_UNITY_BATCH_SIZE})
  if(CMAKE_BUILD_TYPE STREQUAL "Release")
    target_compile_options(${name} PRIVATE -O2)  # after the build type's -O3 on the command line
  endif()
endfunction()

if(BC_PRECOMPILED_HEADERS)
  add_library(bc_test_pch STATIC ${PROJECT_SOURCE_DIR}/tests/support/pch_anchor.cpp)
  target_link_libraries(bc_test_pch PUBLIC bc_project_options GTest::gtest Eigen3::Eigen)
  target_precompile_headers(bc_test_pch PUBLIC <gtest/gtest.h> <Eigen/Dense> <vector> <string> <cmath>)
  bc_speed_up_build(bc_test_pch)  # the same flags as the test binaries that reuse it
endif()

# bc_add_library(name SOURCES ... DEPS ...): a project static library with the project's flags.
function(bc_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_link_libraries(${name} PUBLIC bc_project_options ${ARG_DEPS})
  bc_speed_up_build(${name})
endfunction()

# bc_add_gtest(name SOURCES ... DEPS ... [LABELS ...]): a GoogleTest binary registered with CTest.
function(bc_add_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE bc_project_options ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  bc_speed_up_build(${name})
  if(BC_PRECOMPILED_HEADERS)
    target_precompile_headers(${name} REUSE_FROM bc_test_pch)
  endif()
  include(GoogleTest)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}"
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endfunction()
