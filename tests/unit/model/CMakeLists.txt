bc_add_gtest(test_model SOURCES test_rigid_rotor.cpp test_discretisation.cpp test_machine_parameters.cpp
  DEPS rt_model LABELS unit)
target_compile_definitions(test_model PRIVATE
  BC_REFERENCE_CASES="${PROJECT_SOURCE_DIR}/tests/unit/design/data/octave-design-cases.json")
target_link_libraries(test_model PRIVATE nlohmann_json::nlohmann_json)
