# The paper preset (config/paper) reproduces the paper's experiments (docs/paper.md): the reproduction
# script runs them all through the commission tool in virtual time, the test checks its results.
if(NOT TARGET commission)
  return()
endif()
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME paper_preset_test
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_paper_preset.py
          --commission $<TARGET_FILE:commission> --repo ${PROJECT_SOURCE_DIR})
set_tests_properties(paper_preset_test PROPERTIES LABELS integration TIMEOUT 300)
