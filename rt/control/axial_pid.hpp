#pragma once
/// @file
/// Axial position PID (the paper's separate PID-type axial controller for the point mass (11)).
///
///   e(k)   = z(k) − z_ref
///   ė_f(k) = ė_f(k−1) + T_s/(τ_d + T_s) · ((e(k) − e(k−1))/T_s − ė_f(k−1))   first-order filtered derivative
///   I(k)   = I(k−1) + T_s · e(k)           held while the output saturates in the direction of e
///   u(k)   = sat(−(k_p e + k_i I + k_d ė_f), ±current_limit_a)                 A
///
/// Nothing allocates; nothing throws.

#include "rt/control/gain_set.hpp"

namespace rt::control {

/// Validation of axial gains (reason names the field; nullptr when valid).
const char* validate(const AxialPidGains& gains);

class AxialPid {
 public:
  /// Sets gains (validated; returns the reason on failure and changes nothing).
  const char* set_gains(const AxialPidGains& gains);
  void set_current_limit(double limit_a) { current_limit_a_ = limit_a; }
  /// Clears integrator and derivative memory.
  void reset();
  /// One cycle: position z (m) and reference (m) → current reference (A).
  double update(double z_m, double z_ref_m);
  /// One cycle without a measurement (the bus lost the inputs): the output holds, and the next
  /// `update` takes the derivative and the integral over the whole time since the last measurement.
  double hold() {
    ++held_cycles_;
    return u_;
  }
  /// Bumpless gain change: adjusts the integrator so the output is continuous.
  const char* switch_gains(const AxialPidGains& gains);

  const AxialPidGains& gains() const { return gains_; }
  double output() const { return u_; }
  bool saturated() const { return saturated_; }
  bool finite() const;

 private:
  AxialPidGains gains_{};
  double current_limit_a_ = 5.0;
  double integral_m_s_ = 0.0;
  double prev_error_m_ = 0.0;
  double derivative_m_s_ = 0.0;
  double u_ = 0.0;
  bool first_ = true;
  bool saturated_ = false;
  int held_cycles_ = 0;
};

}  // namespace rt::control
