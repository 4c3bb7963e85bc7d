get_filename_component(FAULTS_REPO_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../../.. ABSOLUTE)
# The fault matrix of docs/faults.md, every cell on the twin in virtual time (≈ seconds).
if(TARGET rt_loop AND TARGET rt_bus_sim AND TARGET rt_design AND TARGET cfg)
  bc_add_gtest(test_fault_matrix_twin SOURCES twin_fault_matrix_test.cpp
    DEPS cfg rt_loop rt_bus_sim rt_twin rt_design rt_model LABELS integration)
  target_compile_definitions(test_fault_matrix_twin PRIVATE BC_REPO_ROOT="${FAULTS_REPO_ROOT}")
endif()

# The bus-fault rows over veth against one ecat-virtual-rig --lockstep process (private network
# namespace; skipped with the kernel's reason only where none can be made).
if(TARGET rt_loop AND TARGET rt_bus_ethercat AND TARGET ecat-virtual-rig AND TARGET cfg)
  bc_add_gtest(test_fault_matrix_veth SOURCES veth_fault_matrix_test.cpp
    DEPS cfg rt_bus_ethercat rt_loop rt_bus_sim rt_twin rt_bus_design_model rt_design rt_model Threads::Threads
    LABELS integration)
  add_dependencies(test_fault_matrix_veth ecat-virtual-rig)
  target_compile_definitions(test_fault_matrix_veth PRIVATE BC_REPO_ROOT="${FAULTS_REPO_ROOT}"
    ECAT_RIG_BIN="$<TARGET_FILE:ecat-virtual-rig>")
endif()
