#pragma once
/// @file
/// Redesign on the updated model: LQR with the first bending mode included (off the cycle).
///
/// Model for the gain set: the 16-state flexible model (flexible_model.hpp), ZOH, plus
/// (latency_cycles − 1) input delay stages. The runtime controller (rt/control) already treats the
/// demand of cycle k as the plant input of the next model step (it propagates x̂ with the demand
/// applied last cycle), which accounts for one cycle; further bus pipelining is modelled by the
/// delay stages. The design runs on the model's own states; the gain set (and `model`) comes out in
/// the gain-set order, the rigid model's [i; q_b; q̇_b] first (gain_set_state_transform), so that
/// switching from the rigid design a user lifts with is bumpless.
///
///   LQR (Bryson, eqs 15-18 of the paper):  Φ_a = [Φ 0; g·C I], Γ_a = [Γ; 0],
///       Q = blkdiag(Cᵀ Q̄₁ C, w_I I₄), Q̄₁ = I/m_n², R = I/u_max²  → DARE (SLICOT SB02OD) → [K K_I]
///   Observer (predictor form, Kalman by duality):  DARE(Φᵀ, Cᵀ, W, V),
///       W = σ_u² Γ Γᵀ + ε I (current-demand disturbance),  V = σ_y² I (sensor noise),
///       L = Φ P Cᵀ (V + C P Cᵀ)⁻¹
///   Prediction on the updated model (the loop as the runtime runs it):
///       controller u = H(z) y with H(z) = z·C_c (zI − A_c)⁻¹ B_c,
///       A_c = [Φ − ΓK − LC, −ΓK_I; 0, I], B_c = [L; g I], C_c = [−K, −K_I]
///       plant seen by the loop P_loop(z) = z⁻¹·C (zI − Φ)⁻¹ Γ
///       input sensitivity S_i = (I − H P_loop)⁻¹; ISO 14839-3 figure per axis = max_f |S_i,jj|
///       stability: eig(Φ_a − Γ_a K_a) and eig(Φ − L C) inside the unit circle (separation).

#include <string>
#include <vector>

#include <Eigen/Core>

#include "rt/control/gain_set.hpp"
#include "rt/ident/flexible_model.hpp"
#include "rt/ident/iso_zones.hpp"
#include "rt/model/state_space.hpp"

namespace rt::ident {

struct RetuneRequest {
  double max_output_deviation_m = 25e-6;   ///< m_n
  double max_input_a = 2.0;                ///< u_max
  double integral_weight = 1e6;            ///< w_I (1/m² for g = 1)
  double integrator_gain_s = 1.0;          ///< g
  double observer_input_noise_a = 1.0;     ///< σ_u
  double observer_sensor_noise_m = 0.5e-6; ///< σ_y
  std::vector<double> analysis_frequencies_hz;  ///< empty = 200 log points 1 Hz … 0.45 f_s
};

struct RetuneResult {
  rt::model::DiscreteStateSpace model;     ///< gain-set model (Φ, Γ, C), states in the gain-set order
  Eigen::MatrixXd k, k_i, l;
  Eigen::VectorXcd controller_poles;       ///< eig(Φ_a − Γ_a K_a)
  Eigen::VectorXcd observer_poles;         ///< eig(Φ − LC)
  double controller_spectral_radius = 0.0;
  double observer_spectral_radius = 0.0;
  bool stable = false;
  double dare_relative_residual = 0.0;
  std::vector<double> frequencies_hz;
  std::vector<Matrix4cd> input_sensitivity;          ///< predicted S_i
  Eigen::Vector4d sensitivity_peak = Eigen::Vector4d::Zero();  ///< max_f |S_i,jj| per axis
  Eigen::Vector4d sensitivity_peak_hz = Eigen::Vector4d::Zero();
  double worst_peak = 0.0;
  IsoZone zone = IsoZone::D;               ///< of worst_peak
  ZoneLimits limits;
  rt::control::RadialGainSet gains;        ///< for the loop (load_gains)
};

/// The similarity x_gs = T·x that orders the flexible model's states as the gain-set convention
/// wants: [i; q_b = T_b·q; q̇_b = T_b·q̇; η; η̇; delay stages] (n = 16 + delay states).
Eigen::MatrixXd gain_set_state_transform(const FlexibleModelParameters& model, int n);

/// Throws rt::design::DesignError naming the request field on a bad request (the same checks as a
/// radial design: rt::design::validate_bryson_weights) or when a Riccati equation has no
/// stabilising solution, and std::invalid_argument naming the model field on a bad model.
RetuneResult retune_lqr(const FlexibleModelParameters& model, const RetuneRequest& request = {});

/// Predicted input sensitivity of a gain set on a (possibly different) plant FRF seen by the loop.
std::vector<Matrix4cd> predicted_input_sensitivity(const rt::control::RadialGainSet& gains,
                                                   const std::vector<Matrix4cd>& plant_loop,
                                                   const std::vector<double>& frequencies_hz);

}  // namespace rt::ident
