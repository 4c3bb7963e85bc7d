#pragma once
/// @file
/// Designs → the runtime gain sets of rt/control/gain_set.hpp (bounded-capacity, non-allocating).

#include "rt/control/gain_set.hpp"
#include "rt/design/axial_pid.hpp"
#include "rt/design/radial_design.hpp"

namespace rt::design {

/// The one assembly of a runtime gain set: estimator model Φ (n×n), Γ (n×4), C (4×n), gains K (4×n),
/// K_I (4×4), L (n×4), the sample time and the integrator gain g. Throws DesignError
/// (dimension_mismatch) unless 1 ≤ n ≤ kMaxEstimatorStates and every size fits.
rt::control::RadialGainSet make_radial_gain_set(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma,
                                                const Eigen::MatrixXd& c, const Eigen::MatrixXd& k,
                                                const Eigen::MatrixXd& k_i, const Eigen::MatrixXd& l,
                                                double sample_time_s, double integrator_gain_s);

/// make_radial_gain_set of a design (its discrete model, gains and integrator convention).
rt::control::RadialGainSet to_radial_gain_set(const RadialDesign& design);

rt::control::AxialPidGains to_axial_pid_gains(const AxialPidDesign& design, double sample_time_s);

}  // namespace rt::design
