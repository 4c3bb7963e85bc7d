#include "rt/design/observer.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "rt/design/design_error.hpp"

namespace rt::design {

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
    const DesignErrorCode code =
        error.code() == DesignErrorCode::uncontrollable ? DesignErrorCode::not_detectable : error.code();
    throw DesignError(code, "observer_poles", std::string("observer (dual placement): ") + error.what());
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
