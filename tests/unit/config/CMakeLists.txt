# The loaders in config/loader: machine, design request (observer option included), server, EtherCAT
# segment and digital-twin (rig-sim.json) files.
bc_add_area_gtest(SOURCES test_machine_config.cpp test_design_json.cpp test_observer_request_json.cpp
  test_server_config.cpp test_ethercat_config.cpp test_rig_sim_config.cpp
  DEPS cfg rt_design rt_twin rt_bus test_ethercat_machine_config nlohmann_json::nlohmann_json)
target_compile_definitions(${BC_TEST_TARGET} PRIVATE BC_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config"
  ECAT_CONFIG_FILE="${PROJECT_SOURCE_DIR}/config/ethercat.json")
