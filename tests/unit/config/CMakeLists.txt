bc_add_gtest(test_config SOURCES test_machine_config.cpp test_design_json.cpp test_server_config.cpp DEPS cfg rt_design LABELS unit)
target_compile_definitions(test_config PRIVATE BC_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
