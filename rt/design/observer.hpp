#pragma once
/// @file
/// State estimator of eq. (14), predictor form:
///   x̂(k+1) = Φ x̂(k) + Γ u(k) + L (y(k) − C x̂(k)),   error e(k+1) = (Φ − L C) e(k)
/// L by duality: L = place(Φᵀ, Cᵀ, p_o)ᵀ.
/// Observer poles `factor` times faster than given closed-loop poles, in the continuous sense:
/// s = ln(z)/T_s → factor·s, i.e. z_o = z^factor (principal branch). From n_c closed-loop poles the
/// n estimator poles are the n fastest (smallest |z|), taken whole-pair so the set stays
/// self-conjugate (the slowest ones usually belong to the integral action, which needs no observer).

#include <complex>
#include <vector>

#include <Eigen/Core>

#include "rt/design/pole_placement.hpp"

namespace rt::design {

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

}  // namespace rt::design
