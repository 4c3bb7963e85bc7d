# tools/ecat-virtual-rig: the command-line parser both EtherCAT tools share.
bc_add_area_gtest(SOURCES test_ecat_command_line.cpp ${PROJECT_SOURCE_DIR}/tools/ecat-virtual-rig/command_line.cpp)
