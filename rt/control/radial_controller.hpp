#pragma once
/// @file
/// Runtime radial controller: discrete state feedback with a predictor estimator and integral action,
/// paper eqs (12)-(14), run from a `RadialGainSet`, with per-end current saturation and anti-windup.
///
/// Timing (one sample of computation delay, which is what the predictor form assumes): at cycle k the
/// loop has just sent u(k) and read y(k). `update` then computes
///
///   x_I(k+1) = x_I(k) + g·(y(k) − r(k))           g = integrator_gain_s; frozen while saturated
///   x̂(k+1)  = Φ x̂(k) + Γ u(k) + L (y(k) − C x̂(k))  with u(k) the *applied* (saturated) current
///   u(k+1)   = sat(−K x̂(k+1) − K_I x_I(k+1))
///
/// and returns u(k+1), the current to send at the next exchange. Saturation limits the magnitude of
/// each end's (i_x, i_y) pair to `current_limit_a` (the drive's dq current limit is a magnitude), keeping
/// its direction. Anti-windup is directional conditional integration: while an end saturates, the
/// integrator holds only if its step Δu = −K_I·g·(y − r) would push that end further into the limit
/// (a plain freeze would disable the integral action that low-stiffness designs, e.g. the paper's
/// pole placement, need to pull the rotor off the backup bearing). The estimator always sees the
/// applied current, so it stays consistent with the plant.
///
/// Bumpless switching: `switch_gains` keeps the physical estimator states (the leading
/// min(n_old, n_new) states, same order by the gain-set convention) and solves the new integrator state
/// from K_I,new · x_I = −u − K_new · x̂ so the next output equals the last applied one.
///
/// All storage is bounded-capacity: nothing here allocates.

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "rt/control/gain_set.hpp"

namespace rt::control {

using RadialVector = Eigen::Matrix<double, kRadialInputs, 1>;

/// Result of validating a gain set (nullptr reason = valid).
struct GainCheck {
  bool ok = true;
  const char* reason = nullptr;  ///< static string naming the offending field
};

/// Checks sizes and finiteness of a gain set: n_states in [1, kMaxEstimatorStates], phi n×n, gamma n×4,
/// c 4×n, k 4×n, l n×4, k_i invertible, all finite, sample time > 0.
GainCheck validate(const RadialGainSet& gains);

class RadialController {
 public:
  RadialController() = default;

  /// Loads a validated gain set and resets the states to zero. Returns the validation result; on
  /// failure nothing changes.
  GainCheck load(const RadialGainSet& gains);
  /// Zeroes the estimator, integrator and last output (used when the currents are switched on).
  void reset();
  /// Starts the estimator at the state consistent with the measured sensor positions (lift-up from the
  /// backup bearings: the rotor rests 0.3 mm off centre, and an estimator started at x̂ = 0 would see a
  /// 300 µm innovation and answer with a saturated transient of arbitrary sign). Minimum-norm solution
  /// of C x̂ = y:  x̂ = Cᵀ (C Cᵀ)⁻¹ y  (for the rigid model only the bearing positions are non-zero;
  /// currents and velocities start at 0). Integrator and output are zeroed. No allocation.
  void initialise_from_measurement(const RadialVector& y_m);
  /// Replaces the gains while running, bumplessly (see file comment). On failure nothing changes.
  GainCheck switch_gains(const RadialGainSet& gains);

  /// One cycle (see file comment). `y_m`: sensor positions (m); `r_m`: reference (m);
  /// `applied_a`: the current applied during this cycle (A). Returns the next current reference.
  const RadialVector& update(const RadialVector& y_m, const RadialVector& r_m, const RadialVector& applied_a);
  /// One cycle without a measurement (the bus lost this cycle's inputs): the estimator predicts
  /// x̂(k+1) = Φ x̂(k) + Γ u(k) with no correction, the integrator holds, and the output is
  /// −K x̂(k+1) − K_I x_I as usual. The model keeps the loop closed on the estimate while the
  /// estimation error grows with the plant's unstable modes, so a burst of a few cycles costs the
  /// rotor little where holding the last current, or correcting on stale positions, would not.
  const RadialVector& predict_without_measurement(const RadialVector& applied_a);

  /// Per-end magnitude limit of the current reference, A.
  void set_current_limit(double limit_a) { current_limit_a_ = limit_a; }
  double current_limit() const { return current_limit_a_; }

  bool loaded() const { return gains_.n_states > 0; }
  const RadialGainSet& gains() const { return gains_; }
  const BoundedVector& estimate() const { return x_hat_; }
  const RadialVector& integrator() const { return x_i_; }
  const RadialVector& output() const { return u_; }
  /// True when the last output was limited at either end.
  bool saturated() const { return saturated_; }
  /// True when every state, integrator and output is finite.
  bool finite() const;

 private:
  /// update (y_m given) or predict_without_measurement (y_m null).
  const RadialVector& step(const RadialVector* y_m, const RadialVector& r_m, const RadialVector& applied_a);

  RadialGainSet gains_{};
  BoundedVector x_hat_;
  BoundedVector scratch_;
  RadialVector x_i_ = RadialVector::Zero();
  RadialVector u_ = RadialVector::Zero();
  double current_limit_a_ = 10.0;
  bool saturated_ = false;
};

}  // namespace rt::control
