if(NOT TARGET commission_experiments)  # the unit-only (sanitizer) build does not add tools/
  add_subdirectory(${PROJECT_SOURCE_DIR}/tools/commission ${CMAKE_BINARY_DIR}/tools/commission)
endif()
bc_add_gtest(test_commission_rotation SOURCES test_rotation_metrics.cpp test_resting_rotor_check.cpp
  DEPS commission_experiments LABELS unit)
