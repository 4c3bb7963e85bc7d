#pragma once
/// @file
/// A radial controller gain set as the realtime loop runs it: discrete state feedback with a
/// predictor-form estimator and integral action, paper eqs (12)-(14).
///
///   x̂(k+1)  = Φ x̂(k) + Γ u(k) + L (y(k) − C x̂(k))          (14), predictor form
///   x_I(k+1) = x_I(k) + integrator_gain_s · (y(k) − r(k))     (12); integrator_gain_s = 1 (paper,
///                                                              Octave reference) or T_s (physical units)
///   u(k)     = −K x̂(k) − K_I x_I(k)                            (13)
///
/// Sizes: 4 inputs (i_x D, i_y D, i_x ND, i_y ND, in A), 4 outputs (sensor positions x_D, y_D,
/// x_ND, y_ND, in m), n estimator states (12 for the rigid model (10): actuator currents (4),
/// bearing positions q_b (4), their velocities (4); more when a flexible mode or delay is modelled).
///
/// Storage is Eigen's bounded-capacity dynamic matrices: fixed-size storage on the stack, sized at
/// design time, never allocating, so the loop can hold one and swap it at a cycle boundary.

#include <Eigen/Core>

namespace rt::control {

inline constexpr int kRadialInputs = 4;
inline constexpr int kRadialOutputs = 4;
inline constexpr int kMaxEstimatorStates = 24;

template <int MaxRows, int MaxCols>
using BoundedMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, MaxRows, MaxCols>;
using BoundedVector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxEstimatorStates, 1>;

struct RadialGainSet {
  int n_states = 0;
  double sample_time_s = 50e-6;
  double integrator_gain_s = 1.0;
  BoundedMatrix<kMaxEstimatorStates, kMaxEstimatorStates> phi;   // n × n
  BoundedMatrix<kMaxEstimatorStates, kRadialInputs> gamma;        // n × 4
  BoundedMatrix<kRadialOutputs, kMaxEstimatorStates> c;           // 4 × n
  BoundedMatrix<kRadialInputs, kMaxEstimatorStates> k;            // 4 × n
  Eigen::Matrix<double, kRadialInputs, kRadialOutputs> k_i =      // 4 × 4 (zero-initialised)
      Eigen::Matrix<double, kRadialInputs, kRadialOutputs>::Zero();
  BoundedMatrix<kMaxEstimatorStates, kRadialOutputs> l;           // n × 4
};

/// Axial PID with a first-order derivative filter, discretised at the loop's sample time.
///   u = −(k_p e + k_i ∫e dt + k_d · ė_filtered),  e = z − z_ref,  ė filtered by τ_d
struct AxialPidGains {
  double k_p_a_per_m = 0.0;
  double k_i_a_per_m_s = 0.0;
  double k_d_a_s_per_m = 0.0;
  double derivative_filter_s = 0.0;
  double sample_time_s = 50e-6;
};

}  // namespace rt::control
