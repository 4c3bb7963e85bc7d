bc_add_gtest(test_rt_closed_loop SOURCES test_rig_closed_loop.cpp
  DEPS rt_loop rt_bus_sim rt_twin rt_bus_design_model rt_design rt_model LABELS integration)
bc_add_gtest(test_rt_tolerance_margins SOURCES test_tolerance_margins.cpp
  DEPS rt_loop rt_bus_sim rt_twin rt_bus_design_model rt_design rt_model LABELS integration)
