# Step I: rigid rotor, actuator, full, axial models; ZOH and integral augmentation. Eigen only.
bc_add_library(rt_model SOURCES
  machine_parameters.cpp rigid_rotor.cpp radial_model.cpp axial_model.cpp discretisation.cpp
  DEPS Eigen3::Eigen)
