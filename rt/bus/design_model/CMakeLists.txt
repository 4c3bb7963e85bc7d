# Step IV: a Bus over the design model (10)+(11) with gravity and a hard backup-bearing stop.
bc_add_library(rt_bus_design_model SOURCES design_model_bus.cpp DEPS rt_bus rt_model Eigen3::Eigen)
