# Step VI estimation and the retune (off the realtime path): FRF, model fit, ISO zones, redesign.
bc_add_library(rt_ident SOURCES
  excitation_session.cpp frf.cpp flexible_model.cpp identification_run.cpp iso_zones.cpp mode_estimate.cpp retune.cpp parameter_fit.cpp
  DEPS rt_excite rt_loop rt_design rt_model Eigen3::Eigen)
add_subdirectory(export)
