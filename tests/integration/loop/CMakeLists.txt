bc_add_area_gtest(SOURCES test_rig_closed_loop.cpp
  DEPS rt_loop rt_bus_sim rt_twin rt_bus_design_model rt_design rt_model)
