# tools/ecat-virtual-rig: the command-line parser both EtherCAT tools share, and the virtual rig's
# fault commands.
bc_add_area_gtest(SOURCES test_ecat_command_line.cpp ${PROJECT_SOURCE_DIR}/tools/ecat-virtual-rig/command_line.cpp
  test_ecat_fault_commands.cpp ${PROJECT_SOURCE_DIR}/tools/ecat-virtual-rig/fault_commands.cpp)

# tools/commission: the rotation metrics and the resting-rotor check of the commission tool.
if(NOT TARGET commission_experiments)  # the unit-only (sanitizer) build does not add tools/
  add_subdirectory(${PROJECT_SOURCE_DIR}/tools/commission ${CMAKE_BINARY_DIR}/tools/commission)
endif()
bc_add_area_gtest(VARIANT commission
  SOURCES test_commission_rotation_metrics.cpp test_commission_resting_rotor_check.cpp
  DEPS commission_experiments)
