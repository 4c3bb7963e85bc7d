# The paper preset (config/paper) reproduces the paper's experiments (docs/paper.md): the reproduction
# script runs them all through the commission tool in virtual time, the test checks its results.
if(NOT TARGET commission)
  return()
endif()
find_package(Python3 COMPONENTS Interpreter REQUIRED)
bc_add_script_test(${Python3_EXECUTABLE} test_paper_preset.py
  ARGS --commission $<TARGET_FILE:commission> --repo ${PROJECT_SOURCE_DIR})
set_tests_properties(${BC_TEST_NAME} PROPERTIES TIMEOUT 300)
