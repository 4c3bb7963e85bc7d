find_package(benchmark REQUIRED)
add_executable(bench_design bench_design.cpp)
target_link_libraries(bench_design PRIVATE bc_project_options rt_design benchmark::benchmark)
