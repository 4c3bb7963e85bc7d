bc_add_gtest(test_design SOURCES test_riccati.cpp test_pole_placement.cpp test_observer.cpp
  test_radial_design.cpp test_analysis.cpp test_axial_pid.cpp test_dare_published.cpp
  DEPS rt_design nlohmann_json::nlohmann_json LABELS unit)
target_compile_definitions(test_design PRIVATE
  BC_REFERENCE_CASES="${CMAKE_CURRENT_SOURCE_DIR}/data/octave-design-cases.json")
# The observer-method option as parsed by config/loader (cfg) for POST /api/designs and the CLI.
bc_add_gtest(test_design_request_json SOURCES test_observer_request_json.cpp DEPS cfg rt_design LABELS unit)
