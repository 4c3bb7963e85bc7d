# `commission`: steps I-III from the command line (model and controller design as JSON).
add_executable(commission main.cpp command_line.cpp)
target_link_libraries(commission PRIVATE bc_project_options cfg rt_design)
