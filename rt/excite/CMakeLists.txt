# Step VI excitation: stepped sine and orthogonal multisine (realtime generators; their plans, tables and
# analysis off the cycle), lock-in accumulators, the shared abort envelope and guard.
bc_add_library(rt_excite SOURCES envelope_guard.cpp excitation_run.cpp lock_in.cpp multisine.cpp multisine_analysis.cpp
  multisine_plan.cpp multisine_tables.cpp plan_checks.cpp stepped_sine.cpp DEPS Eigen3::Eigen)
