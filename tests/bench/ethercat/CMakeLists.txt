# Per-cycle CPU cost of the EtherCAT master (and, separately, of the emulated slaves).
add_executable(ethercat_bench ethercat_bench.cpp ${CMAKE_CURRENT_SOURCE_DIR}/../../unit/ethercat/test_config.cpp)
target_include_directories(ethercat_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../unit/ethercat)
target_link_libraries(ethercat_bench PRIVATE bc_project_options rt_bus_ethercat benchmark::benchmark)
