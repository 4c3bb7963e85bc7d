add_executable(bench_loop bench_loop.cpp)
target_link_libraries(bench_loop PRIVATE bc_project_options cfg rt_loop rt_bus_sim rt_twin rt_bus_design_model rt_design
  rt_model benchmark::benchmark)
target_compile_definitions(bench_loop PRIVATE BC_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
add_executable(bench_wall_loop bench_wall_loop.cpp)
target_link_libraries(bench_wall_loop PRIVATE bc_project_options rt_loop rt_bus_sim rt_twin rt_design rt_model)
# Instruction counts per cycle under callgrind (docs/realtime.md, Benchmarks); needs valgrind's header.
if(EXISTS /usr/include/valgrind/callgrind.h)
  add_executable(bench_cycle_instructions bench_cycle_instructions.cpp)
  target_link_libraries(bench_cycle_instructions PRIVATE bc_project_options rt_loop rt_bus_sim rt_twin rt_design rt_model)
endif()
