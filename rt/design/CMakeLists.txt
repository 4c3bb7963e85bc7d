# Steps II-III: LQR (SLICOT SB02OD), pole placement (SB01BD, KNV), observer, analysis, axial PID.
bc_add_library(rt_design SOURCES
  design_error.cpp riccati.cpp pole_placement.cpp observer.cpp radial_design.cpp analysis.cpp
  axial_pid.cpp gain_set_conversion.cpp
  DEPS rt_model Eigen3::Eigen ${SLICOT_LIBRARY} LAPACK::LAPACK gfortran)
