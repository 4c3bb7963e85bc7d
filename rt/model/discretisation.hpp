#pragma once
/// @file
/// Zero-order-hold discretisation and the integral-augmented system, paper eq. (12).
///
///   expm([A B; 0 0]·T_s) = [Φ Γ; 0 I]          (exact ZOH, Padé scaling-and-squaring)
///   Φ_a = [Φ 0; g·C I],  Γ_a = [Γ; 0],  r enters as −g·I                         (12)
///   x_I(k+1) = x_I(k) + g·(C x(k) − r(k)),  g = integrator_gain_s (1 as in the paper, or T_s)

#include "rt/model/state_space.hpp"

namespace rt::model {

/// Throws std::invalid_argument naming "sample_time_s" (non-positive or non-finite) or the matrix
/// whose sizes do not agree.
DiscreteStateSpace discretise_zoh(const ContinuousStateSpace& continuous, double sample_time_s);

struct AugmentedSystem {
  Eigen::MatrixXd phi_a;      ///< (n+p) × (n+p)
  Eigen::MatrixXd gamma_a;    ///< (n+p) × m
  Eigen::MatrixXd reference;  ///< (n+p) × p: [0; −g I]
  double integrator_gain_s = 1.0;
};

AugmentedSystem augment_with_integrators(const DiscreteStateSpace& discrete, double integrator_gain_s);

}  // namespace rt::model
