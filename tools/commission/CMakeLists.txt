# `commission`: steps I-V, the rotation test and step VI from the command line (JSON on stdout), and
# the twin's linearised plant for a rig-sim file (the truth an identification on the twin is judged
# against). The experiments are a library so tests/unit/tools can check them (also in the unit-only
# sanitizer build, which adds this directory from there and skips the executable).
bc_add_library(commission_experiments SOURCES twin_experiments.cpp rotation_metrics.cpp resting_rotor_check.cpp identification_step.cpp
  twin_frf.cpp
  DEPS rt_design rt_ident rt_excite rt_loop rt_bus_sim rt_bus_design_model rt_model rt_twin cfg nlohmann_json::nlohmann_json)
if(NOT BC_UNIT_TESTS_ONLY)
  add_executable(commission main.cpp command_line.cpp)
  target_link_libraries(commission PRIVATE bc_project_options cfg rt_design commission_experiments)
endif()
