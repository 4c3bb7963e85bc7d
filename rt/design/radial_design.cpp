#include "rt/design/radial_design.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>

#include "rt/design/design_error.hpp"
#include "rt/design/observer.hpp"
#include "rt/design/riccati.hpp"
#include "rt/model/discretisation.hpp"
#include "rt/model/radial_model.hpp"

namespace rt::design {

void validate_bryson_weights(double max_output_deviation_m, double max_input_a, double integral_weight,
                             double integrator_gain_s) {
  require_positive("max_output_deviation_m", max_output_deviation_m);
  require_positive("max_input_a", max_input_a);
  require_positive("integral_weight", integral_weight);
  require_positive("integrator_gain_s", integrator_gain_s);
}

namespace {

constexpr int kInputs = 4;
constexpr int kOutputs = 4;

void validate_request(const RadialDesignRequest& request) {
  validate_bryson_weights(request.max_output_deviation_m, request.max_input_a, request.integral_weight,
                          request.integrator_gain_s);
  require_positive("observer_factor", request.observer_factor);
  require_positive("observer_process_noise_a", request.observer_process_noise_a);
  require_positive("observer_sensor_noise_m", request.observer_sensor_noise_m);
  if (request.observer_method == ObserverMethod::kalman && !request.requested_observer_poles.empty()) {
    throw DesignError(DesignErrorCode::invalid_input, "observer_poles",
                      "explicit observer poles need observer_method \"pole_placement\" (the Kalman observer has none to request)");
  }
  if (request.observer_factor < 1.0 || request.observer_factor > 100.0) {
    throw DesignError(DesignErrorCode::invalid_input, "observer_factor",
                      "= " + std::to_string(request.observer_factor) + ": must lie in [1, 100]");
  }
  if (!std::isfinite(request.speed_rad_s)) {
    throw DesignError(DesignErrorCode::invalid_input, "speed_rad_s", "must be finite");
  }
  if (request.max_output_deviation_m > 1e-2) {
    throw DesignError(DesignErrorCode::invalid_input, "max_output_deviation_m",
                      "= " + std::to_string(request.max_output_deviation_m) + " m: larger than 10 mm (unit mistake?)");
  }
}

void validate_poles(const std::vector<std::complex<double>>& poles, std::size_t expected, const std::string& field) {
  if (poles.size() != expected) {
    throw DesignError(DesignErrorCode::invalid_input, field,
                      "needs " + std::to_string(expected) + " poles, got " + std::to_string(poles.size()));
  }
  for (std::size_t i = 0; i < poles.size(); ++i) {
    const auto& pole = poles[i];
    if (!std::isfinite(pole.real()) || !std::isfinite(pole.imag())) {
      throw DesignError(DesignErrorCode::non_finite, field + "[" + std::to_string(i) + "]", "must be finite");
    }
    if (!(std::abs(pole) < 1.0)) {
      throw DesignError(DesignErrorCode::invalid_input, field + "[" + std::to_string(i) + "]",
                        "|z| = " + std::to_string(std::abs(pole)) + " must be < 1 (discrete-time, stable)");
    }
  }
}

/// Physical state scaling: currents in units of u_max, positions in m_n, velocities in m_n·ω₀
/// (ω₀ = √(K_x/m)), integral states in m_n (a one-sample sum, g = 1) or m_n·T_s (g = T_s).
Eigen::VectorXd state_scaling(const rt::model::MachineParameters& parameters, const RadialDesignRequest& request,
                              bool with_integrators) {
  const double omega0 = std::sqrt(parameters.position_stiffness_n_per_m / parameters.mass_kg);
  Eigen::VectorXd scale(with_integrators ? 16 : 12);
  scale.segment(0, 4).setConstant(request.max_input_a);
  scale.segment(4, 4).setConstant(request.max_output_deviation_m);
  scale.segment(8, 4).setConstant(request.max_output_deviation_m * omega0);
  if (with_integrators) scale.segment(12, 4).setConstant(request.max_output_deviation_m * request.integrator_gain_s);
  return scale;
}

/// The paper's Step III observer: poles `observer_factor` times faster (or as requested), placed
/// by duality in the scaled coordinates.
void place_factor_observer(RadialDesign& design, RadialDesignRequest& request, const Eigen::VectorXd& dxo,
                           const Eigen::VectorXd& dy) {
  const int n = static_cast<int>(design.discrete.phi.rows());
  if (request.requested_observer_poles.empty()) {
    // Pole placement: speed up the poles the designer asked for (a repeated pole stays exactly
    // repeated instead of inheriting its numerical splitting); LQR: the optimal closed-loop poles.
    Eigen::VectorXcd base = design.closed_loop_poles;
    if (request.method == DesignMethod::pole_placement) {
      base = Eigen::Map<const Eigen::VectorXcd>(request.requested_poles.data(),
                                                static_cast<Eigen::Index>(request.requested_poles.size()));
    }
    design.requested_observer_poles = faster_observer_poles(base, request.observer_factor, n);
  } else {
    design.requested_observer_poles = request.requested_observer_poles;
  }
  validate_poles(design.requested_observer_poles, static_cast<std::size_t>(n), "observer_poles");
  const Eigen::MatrixXd phi_o = dxo.cwiseInverse().asDiagonal() * design.discrete.phi * dxo.asDiagonal();
  const Eigen::MatrixXd c_o = dy.cwiseInverse().asDiagonal() * design.discrete.c * dxo.asDiagonal();
  const ObserverDesign observer =
      design_observer(phi_o, c_o, design.requested_observer_poles, request.observer_placement_method);
  design.l = dxo.asDiagonal() * observer.l * dy.cwiseInverse().asDiagonal();
  design.observer_method_used = observer.method_used;
  design.observer_eigenvector_condition = observer.eigenvector_condition;
  design.observer_max_pole_error = observer.max_pole_error;
}

}  // namespace

const char* to_string(DesignMethod method) {
  return method == DesignMethod::lqr ? "lqr" : "pole_placement";
}

RadialDesignRequest default_request(const rt::model::MachineParameters& parameters, DesignMethod method) {
  RadialDesignRequest request;
  request.method = method;
  request.max_output_deviation_m = parameters.bryson.max_output_deviation_m;
  request.max_input_a = parameters.bryson.max_input_a;
  request.integral_weight = parameters.bryson.integral_weight;
  request.integrator_gain_s = parameters.bryson.integrator_gain_s;
  request.observer_factor = parameters.bryson.observer_speed_factor;
  return request;
}

std::vector<std::complex<double>> paper_initial_poles(const rt::model::MachineParameters& parameters, int n) {
  const double pole = std::exp(-std::sqrt(parameters.position_stiffness_n_per_m / parameters.mass_kg) *
                               parameters.sample_time_s);
  return std::vector<std::complex<double>>(static_cast<std::size_t>(n), {pole, 0.0});
}

RadialDesign design_radial(const rt::model::MachineParameters& parameters, const RadialDesignRequest& request_in) {
  validate_request(request_in);
  RadialDesign design;
  design.request = request_in;
  RadialDesignRequest& request = design.request;

  const rt::model::RadialModel model = rt::model::build_radial_model(parameters, request.speed_rad_s);
  design.sample_time_s = parameters.sample_time_s;
  design.continuous = model.continuous;
  design.discrete = rt::model::discretise_zoh(model.continuous, parameters.sample_time_s);
  const rt::model::AugmentedSystem augmented =
      rt::model::augment_with_integrators(design.discrete, request.integrator_gain_s);
  design.phi_a = augmented.phi_a;
  design.gamma_a = augmented.gamma_a;
  const int n = static_cast<int>(design.discrete.phi.rows());
  const int n_a = static_cast<int>(design.phi_a.rows());

  const Eigen::VectorXd dx = state_scaling(parameters, request, true);
  const Eigen::VectorXd du = Eigen::VectorXd::Constant(kInputs, request.max_input_a);
  Eigen::MatrixXd k_full;
  if (request.method == DesignMethod::lqr) {
    // Bryson (16)-(18) plus the integral weight.
    const Eigen::MatrixXd& c = design.discrete.c;
    design.q = Eigen::MatrixXd::Zero(n_a, n_a);
    design.q.topLeftCorner(n, n) = c.transpose() * c / (request.max_output_deviation_m * request.max_output_deviation_m);
    design.q.bottomRightCorner(kOutputs, kOutputs) =
        request.integral_weight * Eigen::MatrixXd::Identity(kOutputs, kOutputs);
    design.r = Eigen::MatrixXd::Identity(kInputs, kInputs) / (request.max_input_a * request.max_input_a);
    const DareSolution dare = solve_dare(design.phi_a, design.gamma_a, design.q, design.r, dx, du);
    k_full = dare.k;
    design.p = dare.p;
    design.dare_relative_residual = dare.relative_residual;
    design.dare_reciprocal_condition = dare.reciprocal_condition;
    design.placement_method_used = PlacementMethod::automatic;
  } else {
    if (request.requested_poles.empty()) request.requested_poles = paper_initial_poles(parameters, n_a);
    validate_poles(request.requested_poles, static_cast<std::size_t>(n_a), "requested_poles");
    // Place in the scaled coordinates (eigenvalues are similarity invariant): better conditioned.
    const Eigen::MatrixXd phi_s = dx.cwiseInverse().asDiagonal() * design.phi_a * dx.asDiagonal();
    const Eigen::MatrixXd gamma_s = dx.cwiseInverse().asDiagonal() * design.gamma_a * du.asDiagonal();
    PolePlacementResult placed;
    try {
      placed = place_poles(phi_s, gamma_s, request.requested_poles, request.placement_method);
    } catch (const DesignError& error) {
      throw DesignError(error.code(), "requested_poles", error.what());
    }
    k_full = du.asDiagonal() * placed.k * dx.cwiseInverse().asDiagonal();
    design.placement_method_used = placed.method_used;
    design.controller_eigenvector_condition = placed.eigenvector_condition;
    design.controller_max_pole_error = placed.max_pole_error;
  }
  design.k = k_full.leftCols(n);
  design.k_i = k_full.rightCols(kOutputs);
  design.closed_loop_poles = (design.phi_a - design.gamma_a * k_full).eigenvalues();
  design.spectral_radius = design.closed_loop_poles.cwiseAbs().maxCoeff();
  if (!(design.spectral_radius < 1.0)) {
    throw DesignError(DesignErrorCode::unstable_result, "closed_loop_poles",
                      "spectral radius " + std::to_string(design.spectral_radius) + " >= 1");
  }

  // Step III: observer on (Φ, C), scaled the same way (outputs in units of m_n).
  const Eigen::VectorXd dxo = dx.head(n);
  const Eigen::VectorXd dy = Eigen::VectorXd::Constant(kOutputs, request.max_output_deviation_m);
  design.observer_method = request.observer_method;
  if (request.observer_method == ObserverMethod::kalman) {
    const KalmanObserverDesign kalman =
        design_kalman_observer(design.discrete.phi, design.discrete.gamma, design.discrete.c,
                               request.observer_process_noise_a, request.observer_sensor_noise_m, dxo, dy);
    design.l = kalman.l;
    design.observer_error_covariance = kalman.error_covariance;
    design.observer_dare_relative_residual = kalman.dare_relative_residual;
    design.observer_dare_reciprocal_condition = kalman.dare_reciprocal_condition;
  } else {
    place_factor_observer(design, request, dxo, dy);
  }
  design.observer_poles = (design.discrete.phi - design.l * design.discrete.c).eigenvalues();
  design.observer_spectral_radius = design.observer_poles.cwiseAbs().maxCoeff();
  if (!(design.observer_spectral_radius < 1.0)) {
    throw DesignError(DesignErrorCode::unstable_result, "observer_poles",
                      "spectral radius " + std::to_string(design.observer_spectral_radius) + " >= 1");
  }
  return design;
}

}  // namespace rt::design
