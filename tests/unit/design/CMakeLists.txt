bc_add_area_gtest(SOURCES test_riccati.cpp test_pole_placement.cpp test_observer.cpp
  test_radial_design.cpp test_analysis.cpp test_axial_pid.cpp test_dare_published.cpp
  DEPS rt_design nlohmann_json::nlohmann_json)
target_compile_definitions(${BC_TEST_TARGET} PRIVATE
  BC_REFERENCE_CASES="${PROJECT_SOURCE_DIR}/tests/support/data/octave-design-cases.json")
