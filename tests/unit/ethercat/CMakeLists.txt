bc_add_gtest(ethercat_unit_tests
  SOURCES frame_codec_test.cpp frame_fuzz_test.cpp emulated_esc_test.cpp cia402_test.cpp master_test.cpp
          ethercat_bus_test.cpp allocation_test.cpp config_test.cpp raw_link_test.cpp keep_alive_test.cpp test_config.cpp
  DEPS test_allocation_counter rt_bus_ethercat
  LABELS unit)

# The JSON loader lives in cfg (config/loader/ethercat_config.cpp); tested on its own binary so the
# codec/master tests above do not depend on the rest of cfg.
get_filename_component(ECAT_REPO_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../../.. ABSOLUTE)
bc_add_gtest(ethercat_config_tests
  SOURCES config_loader_test.cpp test_config.cpp
  DEPS cfg rt_bus_ethercat nlohmann_json::nlohmann_json
  LABELS unit)
target_compile_definitions(ethercat_config_tests PRIVATE ECAT_CONFIG_FILE="${ECAT_REPO_ROOT}/config/ethercat.json")

# The command-line parser of the two EtherCAT tools (tools/ecat-virtual-rig), one piece of code for
# both, and the virtual rig's fault commands.
bc_add_gtest(ecat_tools_command_line_tests
  SOURCES command_line_test.cpp ${ECAT_REPO_ROOT}/tools/ecat-virtual-rig/command_line.cpp
    fault_commands_test.cpp ${ECAT_REPO_ROOT}/tools/ecat-virtual-rig/fault_commands.cpp
  LABELS unit)
