# Digital twin + SimBus unit tests (fast, fixed seeds); the allocation counter proves the step allocates nothing.
bc_add_area_gtest(
  SOURCES test_twin_physics.cpp test_twin_drives.cpp test_twin_runtime.cpp
  DEPS test_allocation_counter rt_bus_sim rt_twin rt_bus)
