# Step VI excitation: stepped sine with adaptive amplitude, lock-in accumulators, the abort envelope
# and guard, the plan checks.
bc_add_library(rt_excite SOURCES envelope_guard.cpp excitation_run.cpp lock_in.cpp plan_checks.cpp stepped_sine.cpp
  DEPS Eigen3::Eigen)
