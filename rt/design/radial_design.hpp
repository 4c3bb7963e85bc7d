#pragma once
/// @file
/// Steps II and III for the radial 4-DOF controller: the whole chain from machine parameters to
/// K, K_I and L, with everything a checker (CLI / REST JSON) needs.
///
///   model (10) → ZOH (Φ, Γ) at T_s → augmented (Φ_a, Γ_a) (12) →
///     LQR:  Q = blkdiag(Cᵀ Q̄₁ C, w_I I₄), Q̄₁ = I/m_n², R = I/u_max²   (15)-(18), DARE by SB02OD
///     or pole placement on (Φ_a, Γ_a): requested poles, default the paper's 16-fold
///           z = exp(−√(K_x/m)·T_s)
///   → [K K_I] (13) → observer (14) on (Φ, C), predictor form (see observer.hpp):
///     kalman (default): steady-state Kalman predictor from the dual DARE with
///           W = σ_w² Γ Γᵀ, V = σ_y² I (σ_w = observer_process_noise_a, σ_y = observer_sensor_noise_m);
///     pole_placement: poles `observer_factor` times faster than the LQR closed-loop poles, or than
///           the requested poles for pole placement (the paper's Step III).

#include <complex>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rt/design/observer.hpp"
#include "rt/design/pole_placement.hpp"
#include "rt/model/machine_parameters.hpp"
#include "rt/model/state_space.hpp"

namespace rt::design {

enum class DesignMethod { lqr, pole_placement };

const char* to_string(DesignMethod method);

struct RadialDesignRequest {
  DesignMethod method = DesignMethod::lqr;
  double max_output_deviation_m = 25e-6;   ///< m_n
  double max_input_a = 2.0;                ///< u_max
  double integral_weight = 1e6;            ///< w_I (see BrysonDefaults for units)
  double integrator_gain_s = 1.0;          ///< g of x_I(k+1) = x_I(k) + g·(y − r)
  /// Kalman by default: L is unique and continuous in the inputs. pole_placement is the paper's
  /// factor-faster observer (observer_factor, requested_observer_poles, observer_placement_method).
  ObserverMethod observer_method = ObserverMethod::kalman;
  /// σ_w: input disturbance per current reference, A rms per sample. 0.1 A ≈ K_i·0.1 = 2.9 N of
  /// unmodelled force per bearing (cross-coupling, unbalance, eddy currents); it sets how much the
  /// observer trusts the rigid model. On the twin (600 Hz non-collocated bending mode) the range
  /// 0.01–0.3 A lifts and holds, 1 A destabilises the mode: 0.1 A leaves a factor 3 either way.
  double observer_process_noise_a = 0.1;
  /// σ_y: eddy-current sensor noise, m rms per sample (0.25 µm at 20 kHz, as config/rig-sim.json).
  double observer_sensor_noise_m = 0.25e-6;
  double observer_factor = 10.0;           ///< pole_placement observer only
  double speed_rad_s = 0.0;                ///< Ω for the gyroscopic model option
  /// Pole-placement request for the 16 augmented poles; empty = the paper's 16-fold choice.
  std::vector<std::complex<double>> requested_poles;
  PlacementMethod placement_method = PlacementMethod::automatic;           ///< controller (pole placement)
  PlacementMethod observer_placement_method = PlacementMethod::automatic;  ///< observer
  /// Explicit observer poles (n = 12); empty = factor-faster closed-loop poles.
  std::vector<std::complex<double>> requested_observer_poles;
};

/// Request with the machine's Bryson defaults filled in.
RadialDesignRequest default_request(const rt::model::MachineParameters& parameters, DesignMethod method);

struct RadialDesign {
  RadialDesignRequest request;             ///< inputs as used (poles filled in when defaulted)
  double sample_time_s = 0.0;
  rt::model::ContinuousStateSpace continuous;  ///< A, B, C of (10)
  rt::model::DiscreteStateSpace discrete;      ///< Φ, Γ, C
  Eigen::MatrixXd phi_a, gamma_a;              ///< (12)
  Eigen::MatrixXd q, r;                        ///< LQR weights as used (empty for pole placement)
  Eigen::MatrixXd k;                           ///< 4 × 12 state feedback
  Eigen::MatrixXd k_i;                         ///< 4 × 4 integral gain
  Eigen::MatrixXd l;                           ///< 12 × 4 estimator gain
  Eigen::VectorXcd closed_loop_poles;          ///< eig(Φ_a − Γ_a [K K_I])
  Eigen::VectorXcd observer_poles;             ///< eig(Φ − L C)
  std::vector<std::complex<double>> requested_observer_poles;
  double spectral_radius = 0.0;                ///< of the state-feedback loop
  double observer_spectral_radius = 0.0;
  // LQR diagnostics (0 for pole placement)
  Eigen::MatrixXd p;                           ///< DARE solution
  double dare_relative_residual = 0.0;
  double dare_reciprocal_condition = 0.0;
  // pole-placement diagnostics
  PlacementMethod placement_method_used = PlacementMethod::schur;
  double controller_eigenvector_condition = 0.0;
  double controller_max_pole_error = 0.0;
  ObserverMethod observer_method = ObserverMethod::kalman;
  Eigen::MatrixXd observer_error_covariance;   ///< Kalman: dual DARE solution P (empty otherwise)
  double observer_dare_relative_residual = 0.0;    ///< Kalman only
  double observer_dare_reciprocal_condition = 0.0; ///< Kalman only
  PlacementMethod observer_method_used = PlacementMethod::schur;  ///< pole_placement observer only
  double observer_eigenvector_condition = 0.0;
  double observer_max_pole_error = 0.0;
};

/// The inputs of Bryson's rule (eqs 15-18) as every LQR design here takes them: m_n, u_max, w_I and
/// the integrator gain g, each finite and > 0 (DesignError naming the field otherwise).
void validate_bryson_weights(double max_output_deviation_m, double max_input_a, double integral_weight,
                             double integrator_gain_s);

/// Throws DesignError naming the field (e.g. "max_output_deviation_m", "requested_poles") on bad
/// input, and std::invalid_argument (from the model) on invalid machine parameters.
RadialDesign design_radial(const rt::model::MachineParameters& parameters, const RadialDesignRequest& request);

/// The paper's initial pole choice: n copies of exp(−√(K_x/m)·T_s).
std::vector<std::complex<double>> paper_initial_poles(const rt::model::MachineParameters& parameters, int n);

}  // namespace rt::design
