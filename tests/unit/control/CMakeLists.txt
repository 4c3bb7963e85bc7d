bc_add_gtest(test_rt_control SOURCES test_radial_controller.cpp test_sequencer_supervisor.cpp
  DEPS rt_control LABELS unit)
