# Each test area registers its own binaries in its own folder; unit tests carry the "unit" label
# (they also run under ASan + UBSan), integration tests "integration", browser tests "browser".
add_subdirectory(support)  # shared test code (allocation counter)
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
