# Speed of the full identification: 1–750 Hz over the four radial inputs on the twin in virtual time.
add_executable(bench_ident bench_ident.cpp)
target_link_libraries(bench_ident PRIVATE bc_project_options rt_ident rt_bus_sim rt_twin rt_loop rt_design cfg
  benchmark::benchmark)
# The stepped sine and the multisine side by side on three twins (the table in docs/ident.md).
add_executable(bench_identification_methods bench_identification_methods.cpp)
target_link_libraries(bench_identification_methods PRIVATE bc_project_options rt_ident rt_bus_sim rt_twin rt_loop
  rt_design cfg)
