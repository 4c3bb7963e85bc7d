# Per-cycle CPU cost of the EtherCAT master (and, separately, of the emulated slaves).
add_executable(bench_ethercat bench_ethercat.cpp)
target_link_libraries(bench_ethercat PRIVATE bc_project_options test_ethercat_machine_config rt_bus_ethercat benchmark::benchmark)
