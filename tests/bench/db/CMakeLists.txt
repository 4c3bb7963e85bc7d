# Store benchmarks (Google Benchmark): full-rate ingest as a multiple of real time; range queries.
add_executable(bench_store bench_store.cpp)
target_link_libraries(bench_store PRIVATE bc_project_options bc_db benchmark::benchmark)
# Compact chunks on recorded runs: size, per-channel coding and entropy, ingest, 10 s reads.
add_executable(bench_db_codec bench_db_codec.cpp)
target_link_libraries(bench_db_codec PRIVATE bc_project_options bc_db)
