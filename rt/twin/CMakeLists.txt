# The digital twin: rotor + bending mode, drives (CiA 402, current loops), backup bearings, sensors.
bc_add_library(rt_twin SOURCES
  cia402_state_machine.cpp
  drive_model.cpp
  rotor_mechanics.cpp
  backup_bearing.cpp
  digital_twin.cpp
  DEPS rt_bus Eigen3::Eigen)
