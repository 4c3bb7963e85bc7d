# Store benchmarks (Google Benchmark): full-rate ingest as a multiple of real time; range queries.
add_executable(bench_store bench_store.cpp)
target_link_libraries(bench_store PRIVATE bc_project_options bc_db benchmark::benchmark)
