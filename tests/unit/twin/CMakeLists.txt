# Digital twin + SimBus unit tests (fast, fixed seeds); the allocation counter proves the step allocates nothing.
bc_add_gtest(test_twin
  SOURCES test_twin_physics.cpp test_twin_drives.cpp test_twin_runtime.cpp
  DEPS test_allocation_counter rt_bus_sim rt_twin rt_bus
  LABELS unit)
# The rig-sim.json loader is compiled in directly (it is also part of the cfg library) so this test
# does not depend on the rest of cfg.
bc_add_gtest(test_rig_sim_config
  SOURCES test_rig_sim_config.cpp ${PROJECT_SOURCE_DIR}/config/loader/rig_sim_config.cpp
  DEPS rt_twin rt_bus nlohmann_json::nlohmann_json
  LABELS unit)
