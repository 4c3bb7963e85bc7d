# Digital twin + SimBus unit tests (fast, fixed seeds). allocation_counter.cpp replaces the global
# operator new of this binary to count allocations.
bc_add_gtest(test_twin
  SOURCES test_twin_physics.cpp test_twin_drives.cpp test_twin_runtime.cpp allocation_counter.cpp
  DEPS rt_bus_sim rt_twin rt_bus
  LABELS unit)
