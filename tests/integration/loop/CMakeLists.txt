# The closed loop on the twin, the tolerances' margins and the fault matrix of docs/faults.md, every
# cell on the twin in virtual time (≈ seconds).
bc_add_area_gtest(SOURCES test_rig_closed_loop.cpp test_tolerance_margins.cpp test_fault_matrix_twin.cpp
  DEPS cfg rt_loop rt_bus_sim rt_twin rt_bus_design_model rt_design rt_model)
target_compile_definitions(${BC_TEST_TARGET} PRIVATE BC_REPO_ROOT="${PROJECT_SOURCE_DIR}")

# The fault matrix's bus-fault rows over veth against one ecat-virtual-rig --lockstep process, in a
# private network namespace.
if(TARGET rt_bus_ethercat AND TARGET ecat-virtual-rig)
  bc_add_area_gtest(VARIANT veth SOURCES test_fault_matrix_veth.cpp
    DEPS cfg rt_bus_ethercat rt_loop rt_bus_sim rt_twin rt_bus_design_model rt_design rt_model Threads::Threads)
  add_dependencies(${BC_TEST_TARGET} ecat-virtual-rig)
  target_compile_definitions(${BC_TEST_TARGET} PRIVATE BC_REPO_ROOT="${PROJECT_SOURCE_DIR}"
    ECAT_RIG_BIN="$<TARGET_FILE:ecat-virtual-rig>")
endif()
