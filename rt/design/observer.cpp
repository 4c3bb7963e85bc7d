#include "rt/design/observer.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "rt/design/design_error.hpp"
#include "rt/design/riccati.hpp"

namespace rt::design {
namespace {

/// An error of the dual (control) problem as the observer's: `dual_code` (the dual's "cannot reach
/// this mode") becomes not_detectable, everything else keeps its code; field and prefix are ours.
[[noreturn]] void rethrow_dual_error(const DesignError& error, DesignErrorCode dual_code, const char* field,
                                     const char* prefix) {
  const DesignErrorCode code = error.code() == dual_code ? DesignErrorCode::not_detectable : error.code();
  throw DesignError(code, field, std::string(prefix) + error.what());
}

}  // namespace

const char* to_string(ObserverMethod method) {
  return method == ObserverMethod::kalman ? "kalman" : "pole_placement";
}

bool parse_observer_method(std::string_view text, ObserverMethod& method) {
  if (text == "kalman") {
    method = ObserverMethod::kalman;
  } else if (text == "pole_placement") {
    method = ObserverMethod::pole_placement;
  } else {
    return false;
  }
  return true;
}

std::vector<std::complex<double>> faster_observer_poles(const Eigen::VectorXcd& closed_loop_poles, double factor,
                                                        int n_states) {
  if (!std::isfinite(factor) || factor <= 0.0) {
    throw DesignError(DesignErrorCode::invalid_input, "observer_factor",
                      "= " + std::to_string(factor) + ": must be finite and > 0");
  }
  const Eigen::Index count = closed_loop_poles.size();
  std::vector<Eigen::Index> order(count);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) {
    return std::abs(closed_loop_poles(a)) < std::abs(closed_loop_poles(b));
  });
  std::vector<std::complex<double>> chosen;
  std::vector<bool> taken(count, false);
  for (const Eigen::Index index : order) {
    if (taken[index] || static_cast<int>(chosen.size()) >= n_states) continue;
    const std::complex<double> pole = closed_loop_poles(index);
    if (std::abs(pole) == 0.0 || (pole.imag() == 0.0 && pole.real() < 0.0)) {
      throw DesignError(DesignErrorCode::invalid_input, "closed_loop_poles",
                        "a pole at z = " + std::to_string(pole.real()) +
                            " (zero or negative real) has no faster continuous-time equivalent");
    }
    const bool is_complex = std::abs(pole.imag()) > 1e-12 * std::abs(pole);
    if (!is_complex) {
      taken[index] = true;
      chosen.emplace_back(std::pow(pole.real(), factor), 0.0);
      continue;
    }
    // find its conjugate partner
    Eigen::Index partner = -1;
    double best = 1e-8 * std::abs(pole);
    for (Eigen::Index j = 0; j < count; ++j) {
      if (j == index || taken[j]) continue;
      const double distance = std::abs(closed_loop_poles(j) - std::conj(pole));
      if (distance <= best) {
        best = distance;
        partner = j;
      }
    }
    if (partner < 0) {
      throw DesignError(DesignErrorCode::invalid_input, "closed_loop_poles", "not closed under conjugation");
    }
    if (static_cast<int>(chosen.size()) + 2 > n_states) continue;  // a pair does not fit: try the next real one
    taken[index] = taken[partner] = true;
    const std::complex<double> faster = std::exp(factor * std::log(pole));
    chosen.push_back(faster);
    chosen.push_back(std::conj(faster));
  }
  if (static_cast<int>(chosen.size()) != n_states) {
    throw DesignError(DesignErrorCode::invalid_input, "closed_loop_poles",
                      "could not pick " + std::to_string(n_states) + " self-conjugate observer poles from " +
                          std::to_string(count));
  }
  return chosen;
}

ObserverDesign design_observer(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& c,
                               const std::vector<std::complex<double>>& poles, PlacementMethod method) {
  if (c.cols() != phi.rows()) {
    throw DesignError(DesignErrorCode::dimension_mismatch, "c", "must have as many columns as phi has rows");
  }
  for (std::size_t i = 0; i < poles.size(); ++i) {
    if (!(std::abs(poles[i]) < 1.0)) {
      throw DesignError(DesignErrorCode::invalid_input, "observer_poles[" + std::to_string(i) + "]",
                        "|z| = " + std::to_string(std::abs(poles[i])) + " must be < 1");
    }
  }
  PolePlacementResult dual;
  try {
    dual = place_poles(phi.transpose(), c.transpose(), poles, method);
  } catch (const DesignError& error) {
    // Duality: unreachable modes of (Φᵀ, Cᵀ) are unobservable modes of (Φ, C).
    rethrow_dual_error(error, DesignErrorCode::uncontrollable, "observer_poles", "observer (dual placement): ");
  }
  ObserverDesign design;
  design.l = dual.k.transpose();
  design.requested_poles = poles;
  design.achieved_poles = dual.achieved_poles;
  design.method_used = dual.method_used;
  design.eigenvector_condition = dual.eigenvector_condition;
  design.max_pole_error = dual.max_pole_error;
  return design;
}

}  // namespace rt::design

namespace rt::design {

KalmanObserverDesign design_kalman_observer(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma,
                                            const Eigen::MatrixXd& c, double process_noise_a, double sensor_noise_m,
                                            const Eigen::VectorXd& state_scale, const Eigen::VectorXd& output_scale) {
  if (!std::isfinite(process_noise_a) || process_noise_a <= 0.0) {
    throw DesignError(DesignErrorCode::invalid_input, "observer_process_noise_a",
                      "= " + std::to_string(process_noise_a) + ": must be finite and > 0");
  }
  if (!std::isfinite(sensor_noise_m) || sensor_noise_m <= 0.0) {
    throw DesignError(DesignErrorCode::invalid_input, "observer_sensor_noise_m",
                      "= " + std::to_string(sensor_noise_m) + ": must be finite and > 0");
  }
  if (gamma.rows() != phi.rows() || c.cols() != phi.rows()) {
    throw DesignError(DesignErrorCode::dimension_mismatch, "observer", "gamma rows and c columns must equal phi's size");
  }
  const Eigen::MatrixXd w = process_noise_a * process_noise_a * gamma * gamma.transpose();
  const Eigen::MatrixXd v = sensor_noise_m * sensor_noise_m * Eigen::MatrixXd::Identity(c.rows(), c.rows());
  // Duality: the filter DARE is the control DARE of (Φᵀ, Cᵀ, W, V). A primal scaling x = D_x x̃,
  // y = D_y ỹ becomes the dual scaling D_x⁻¹ (states) and D_y⁻¹ (dual inputs).
  const Eigen::VectorXd dual_state_scale = state_scale.size() ? Eigen::VectorXd(state_scale.cwiseInverse()) : state_scale;
  const Eigen::VectorXd dual_input_scale =
      output_scale.size() ? Eigen::VectorXd(output_scale.cwiseInverse()) : output_scale;
  DareSolution dual;
  try {
    dual = solve_dare(phi.transpose(), c.transpose(), w, v, dual_state_scale, dual_input_scale);
  } catch (const DesignError& error) {
    // Stabilisability of the dual is detectability of (Φ, C); detectability of the dual is
    // "every unstable mode is driven by the process noise".
    rethrow_dual_error(error, DesignErrorCode::not_stabilisable, "observer", "Kalman observer (dual DARE): ");
  }
  KalmanObserverDesign design;
  design.l = dual.k.transpose();
  design.error_covariance = dual.p;
  design.achieved_poles = (phi - design.l * c).eigenvalues();
  design.dare_relative_residual = dual.relative_residual;
  design.dare_reciprocal_condition = dual.reciprocal_condition;
  return design;
}

}  // namespace rt::design
