bc_add_library(rt_control SOURCES rig_state.cpp radial_controller.cpp axial_pid.cpp sequencer.cpp supervisor.cpp
  DEPS rt_bus Eigen3::Eigen)
