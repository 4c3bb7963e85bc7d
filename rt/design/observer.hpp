#pragma once
/// @file
/// State estimator of eq. (14), predictor form:
///   x̂(k+1) = Φ x̂(k) + Γ u(k) + L (y(k) − C x̂(k)),   error e(k+1) = (Φ − L C) e(k)
/// L by duality: L = place(Φᵀ, Cᵀ, p_o)ᵀ.
/// Observer poles `factor` times faster than given closed-loop poles, in the continuous sense:
/// s = ln(z)/T_s → factor·s, i.e. z_o = z^factor (principal branch). From n_c closed-loop poles the
/// n estimator poles are the n fastest (smallest |z|), taken whole-pair so the set stays
/// self-conjugate (the slowest ones usually belong to the integral action, which needs no observer).
///
/// Default (ObserverMethod::kalman): the steady-state Kalman predictor from the dual DARE
///   P = Φ P Φᵀ − Φ P Cᵀ (V + C P Cᵀ)⁻¹ C P Φᵀ + W,   L = Φ P Cᵀ (V + C P Cᵀ)⁻¹,
///   W = σ_w² Γ Γᵀ (an input disturbance of σ_w A rms per sample on every current reference),
///   V = σ_y² I (sensor noise σ_y m rms per sample).
/// P is the unique stabilising solution, so L is a continuous function of the model: a 1-ulp change
/// of a design input moves L by rounding only. Pole placement (KNV) chooses eigenvectors by a local
/// optimisation and can jump between solutions when an input changes by an ulp; it stays available
/// as ObserverMethod::pole_placement with the paper's speed factor.

#include <complex>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "rt/design/pole_placement.hpp"

namespace rt::design {

/// How the estimator gain L is chosen.
enum class ObserverMethod {
  kalman,          ///< steady-state Kalman predictor (dual DARE), noise levels in the request
  pole_placement,  ///< poles `observer_factor` times faster than the closed loop (paper, Step III)
};

const char* to_string(ObserverMethod method);
/// "kalman" | "pole_placement"; false (and `method` unchanged) for anything else.
bool parse_observer_method(std::string_view text, ObserverMethod& method);

struct ObserverDesign {
  Eigen::MatrixXd l;                               ///< n × p estimator gain
  std::vector<std::complex<double>> requested_poles;
  Eigen::VectorXcd achieved_poles;                 ///< eig(Φ − L C)
  PlacementMethod method_used = PlacementMethod::schur;
  double eigenvector_condition = 0.0;
  double max_pole_error = 0.0;
};

/// z^factor for each pole, then the n-pole selection described above. Throws DesignError
/// (invalid_input: factor ≤ 0 or non-finite, fewer than n usable poles, a pole at z = 0 or
/// on the negative real axis where z^factor is not a real-coefficient map).
std::vector<std::complex<double>> faster_observer_poles(const Eigen::VectorXcd& closed_loop_poles, double factor,
                                                        int n_states);

/// Throws DesignError as place_poles does (field names "observer_poles").
ObserverDesign design_observer(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& c,
                               const std::vector<std::complex<double>>& poles,
                               PlacementMethod method = PlacementMethod::automatic);

struct KalmanObserverDesign {
  Eigen::MatrixXd l;                  ///< n × p predictor gain L = Φ P Cᵀ (V + C P Cᵀ)⁻¹
  Eigen::MatrixXd error_covariance;   ///< P: steady-state covariance of the one-step prediction error
  Eigen::VectorXcd achieved_poles;    ///< eig(Φ − L C)
  double dare_relative_residual = 0.0;  ///< of the dual DARE, scaled coordinates (see riccati.hpp)
  double dare_reciprocal_condition = 0.0;
};

/// Kalman predictor for x(k+1) = Φx + Γ(u + w), y = Cx + v, E[wwᵀ] = σ_w² I, E[vvᵀ] = σ_y² I.
/// `state_scale` / `output_scale` (diagonals, physical units of one scaled unit, empty = ones) only
/// condition the SB02OD call. Throws DesignError: invalid_input (σ ≤ 0 or non-finite, field
/// "observer_process_noise_a" / "observer_sensor_noise_m"), dimension_mismatch, not_detectable
/// (an unstable mode of Φ that C cannot see, field "observer"), riccati_failed.
KalmanObserverDesign design_kalman_observer(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma,
                                            const Eigen::MatrixXd& c, double process_noise_a, double sensor_noise_m,
                                            const Eigen::VectorXd& state_scale = {},
                                            const Eigen::VectorXd& output_scale = {});

}  // namespace rt::design
