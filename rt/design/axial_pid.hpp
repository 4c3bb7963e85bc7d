#pragma once
/// @file
/// Axial PID on the point-mass model (11), m z̈ = K_x z + K_i i, u = i:
///   i = −(k_p e + k_i ∫e dt + k_d ė_f),  ė_f = s/(τ_d s + 1)·e
/// Pole placement with an ideal derivative: closed loop
///   m s³ + K_i k_d s² + (K_i k_p − K_x) s + K_i k_i = 0  ≡  m (s + ω_c)³
///   ⇒ k_d = 3 m ω_c / K_i,  k_p = (3 m ω_c² + K_x)/K_i,  k_i = m ω_c³ / K_i
/// then τ_d = 1/(N ω_c). Default ω_c = 2·√(K_x/m) (twice the unstable pole), N = 10.
/// The filtered loop (4th order) is checked for stability; failure throws DesignError.

#include <complex>
#include <vector>

#include "rt/control/gain_set.hpp"
#include "rt/model/machine_parameters.hpp"

namespace rt::design {

struct AxialPidRequest {
  double bandwidth_rad_s = 0.0;          ///< ω_c; ≤ 0 = default 2·√(K_x/m)
  double derivative_filter_ratio = 10.0; ///< N in τ_d = 1/(N ω_c)
};

struct AxialPidDesign {
  AxialPidRequest request;               ///< as used
  double k_p_a_per_m = 0.0;
  double k_i_a_per_m_s = 0.0;
  double k_d_a_s_per_m = 0.0;
  double derivative_filter_s = 0.0;
  double open_loop_pole_rad_s = 0.0;     ///< √(K_x/m)
  std::vector<std::complex<double>> closed_loop_poles;  ///< of the filtered loop, continuous (rad/s)
};

AxialPidDesign design_axial_pid(const rt::model::AxialBearingParameters& axial, const AxialPidRequest& request = {});

}  // namespace rt::design
