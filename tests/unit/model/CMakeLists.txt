bc_add_area_gtest(SOURCES test_rigid_rotor.cpp test_discretisation.cpp test_machine_parameters.cpp
  DEPS rt_model nlohmann_json::nlohmann_json)
target_compile_definitions(${BC_TEST_TARGET} PRIVATE
  BC_REFERENCE_CASES="${PROJECT_SOURCE_DIR}/tests/support/data/octave-design-cases.json")
