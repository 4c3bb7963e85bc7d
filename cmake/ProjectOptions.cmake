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

# bc_add_library(name SOURCES ... DEPS ...): a project static library with the project's flags.
function(bc_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_link_libraries(${name} PUBLIC bc_project_options ${ARG_DEPS})
endfunction()

# bc_add_gtest(name SOURCES ... DEPS ... [LABELS ...]): a GoogleTest binary registered with CTest.
function(bc_add_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE bc_project_options ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  include(GoogleTest)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}"
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endfunction()
