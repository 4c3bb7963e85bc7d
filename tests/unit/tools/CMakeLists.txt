# tools/ecat-virtual-rig: the command-line parser both EtherCAT tools share, and the virtual rig's
# fault commands.
bc_add_area_gtest(SOURCES test_ecat_command_line.cpp ${PROJECT_SOURCE_DIR}/tools/ecat-virtual-rig/command_line.cpp
  test_ecat_fault_commands.cpp ${PROJECT_SOURCE_DIR}/tools/ecat-virtual-rig/fault_commands.cpp)
