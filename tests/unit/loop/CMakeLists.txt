bc_add_gtest(test_rt_loop SOURCES test_loop.cpp
  DEPS test_allocation_counter rt_loop rt_bus_design_model rt_design rt_model Threads::Threads LABELS unit)
bc_add_gtest(test_rt_speed_estimator SOURCES test_speed_estimator.cpp DEPS rt_loop LABELS unit)
