bc_add_gtest(test_rt_loop SOURCES test_loop.cpp
  DEPS test_allocation_counter rt_loop rt_bus_design_model rt_design rt_model Threads::Threads LABELS unit)
