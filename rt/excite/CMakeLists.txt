# Step VI realtime part: stepped sine with adaptive amplitude, lock-in accumulators, abort envelope.
bc_add_library(rt_excite SOURCES lock_in.cpp stepped_sine.cpp DEPS Eigen3::Eigen)
