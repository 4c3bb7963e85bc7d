bc_add_area_gtest(SOURCES test_loop.cpp test_speed_estimator.cpp
  DEPS test_allocation_counter rt_loop rt_bus_design_model rt_design rt_model Threads::Threads)
