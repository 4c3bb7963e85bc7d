# Benchmarks of the digital twin (Google Benchmark): one step free and in contact, one SimBus exchange.
add_executable(bench_twin bench_twin.cpp)
target_link_libraries(bench_twin PRIVATE bc_project_options rt_bus_sim rt_twin rt_bus benchmark::benchmark)
