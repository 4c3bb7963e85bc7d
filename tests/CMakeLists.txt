# Test tree and naming scheme: tests/README.md. Each folder tests/<kind>/<area> registers its own
# binaries; the helpers below derive names and labels from that path, and configuring fails when a
# file or binary breaks the scheme.
add_subdirectory(support)  # code and data shared by more than one test folder

# Files: in unit/ and integration/ every .cpp and .py is a test named test_<subject>; in bench/ every
# .cpp, .py and .mjs is a benchmark named bench_<subject>; in browser/ .mjs files are test_<subject>,
# bench_<subject> or a helper (<name>_harness). Headers are fixtures and may be named freely.
file(GLOB_RECURSE bc_test_sources RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.py
  ${CMAKE_CURRENT_SOURCE_DIR}/integration/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/integration/*.py
  ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.py ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.mjs
  ${CMAKE_CURRENT_SOURCE_DIR}/browser/*.mjs)
foreach(source ${bc_test_sources})
  get_filename_component(file_name ${source} NAME)
  if(source MATCHES "^(unit|integration)/" AND NOT file_name MATCHES "^test_[a-z0-9_]+\\.(cpp|py)$")
    message(FATAL_ERROR "tests/${source}: a test file is named test_<subject> (tests/README.md)")
  elseif(source MATCHES "^bench/" AND NOT file_name MATCHES "^bench_[a-z0-9_]+\\.(cpp|py|mjs)$")
    message(FATAL_ERROR "tests/${source}: a benchmark is named bench_<subject> (tests/README.md)")
  elseif(source MATCHES "^browser/" AND NOT file_name MATCHES "^(test|bench)_[a-z0-9_]+\\.mjs$|_harness\\.mjs$")
    message(FATAL_ERROR "tests/${source}: a browser file is test_<subject>, bench_<subject> or <name>_harness (tests/README.md)")
  endif()
endforeach()

# bc_test_folder(<kind-var> <area-var>): "unit" / "integration" / "browser" and the area of the
# calling folder tests/<kind>/<area> (tests/browser has the area "browser").
function(bc_test_folder kind_var area_var)
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR}/tests ${CMAKE_CURRENT_SOURCE_DIR})
  string(REPLACE "/" ";" parts "${rel}")
  list(GET parts 0 kind)
  list(LENGTH parts depth)
  if(depth GREATER 1)
    list(GET parts 1 area)
  else()
    set(area ${kind})
  endif()
  set(${kind_var} ${kind} PARENT_SCOPE)
  set(${area_var} ${area} PARENT_SCOPE)
endfunction()

# bc_add_area_gtest([VARIANT <v>] SOURCES ... DEPS ...): the folder's GoogleTest binary
# <kind>_<area> (a second one, when its dependencies must differ, <kind>_<area>_<v>), labelled
# <kind>. Sets BC_TEST_TARGET to the target's name for target_compile_definitions and the like.
function(bc_add_area_gtest)
  cmake_parse_arguments(ARG "" "VARIANT" "SOURCES;DEPS" ${ARGN})
  bc_test_folder(kind area)
  set(name ${kind}_${area})
  if(ARG_VARIANT)
    string(APPEND name _${ARG_VARIANT})
  endif()
  bc_add_gtest(${name} SOURCES ${ARG_SOURCES} DEPS ${ARG_DEPS} LABELS ${kind})
  set(BC_TEST_TARGET ${name} PARENT_SCOPE)
endfunction()

# bc_add_script_test(<interpreter> <test_subject.ext> [ARGS ...] [MISSING <what>]): one CTest test
# <area>_<subject> running the script with the interpreter, labelled with the folder's kind. With
# MISSING (the interpreter or another prerequisite is absent) the test is still registered and skips
# saying so, or fails under BC_REQUIRE_ALL_TESTS=1. Sets BC_TEST_NAME for set_tests_properties.
function(bc_add_script_test interpreter script)
  cmake_parse_arguments(ARG "" "MISSING" "ARGS" ${ARGN})
  bc_test_folder(kind area)
  if(NOT script MATCHES "^test_([a-z0-9_]+)\\.[a-z]+$")
    message(FATAL_ERROR "${script}: a test script is named test_<subject> (tests/README.md)")
  endif()
  set(name ${area}_${CMAKE_MATCH_1})
  if(ARG_MISSING)
    add_test(NAME ${name} COMMAND sh ${PROJECT_SOURCE_DIR}/tests/support/missing_prerequisite.sh "${ARG_MISSING}")
    set_tests_properties(${name} PROPERTIES LABELS ${kind} SKIP_RETURN_CODE 77)
  else()
    add_test(NAME ${name} COMMAND ${interpreter} ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${ARG_ARGS})
    set_tests_properties(${name} PROPERTIES LABELS ${kind})
  endif()
  set(BC_TEST_NAME ${name} PARENT_SCOPE)
endfunction()

file(GLOB test_dirs LIST_DIRECTORIES true
  ${CMAKE_CURRENT_SOURCE_DIR}/unit/* ${CMAKE_CURRENT_SOURCE_DIR}/integration/*
  ${CMAKE_CURRENT_SOURCE_DIR}/browser ${CMAKE_CURRENT_SOURCE_DIR}/bench/*)
foreach(dir ${test_dirs})
  if(NOT IS_DIRECTORY ${dir} OR NOT EXISTS ${dir}/CMakeLists.txt)
    continue()
  endif()
  if(BC_UNIT_TESTS_ONLY AND NOT dir MATCHES "/unit/")
    continue()
  endif()
  if(NOT BC_BUILD_BENCHMARKS AND dir MATCHES "/bench/")
    continue()
  endif()
  add_subdirectory(${dir})
endforeach()
