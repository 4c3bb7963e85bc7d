#include "rt/control/axial_pid.hpp"

#include <algorithm>
#include <cmath>

namespace rt::control {

const char* validate(const AxialPidGains& g) {
  if (!std::isfinite(g.k_p_a_per_m)) return "k_p_a_per_m not finite";
  if (!std::isfinite(g.k_i_a_per_m_s)) return "k_i_a_per_m_s not finite";
  if (!std::isfinite(g.k_d_a_s_per_m)) return "k_d_a_s_per_m not finite";
  if (!std::isfinite(g.derivative_filter_s) || g.derivative_filter_s < 0.0) return "derivative_filter_s must be >= 0";
  if (!(g.sample_time_s > 0.0) || !std::isfinite(g.sample_time_s)) return "sample_time_s must be > 0";
  return nullptr;
}

const char* AxialPid::set_gains(const AxialPidGains& gains) {
  if (const char* why = validate(gains)) return why;
  gains_ = gains;
  reset();
  return nullptr;
}

void AxialPid::reset() {
  integral_m_s_ = 0.0;
  prev_error_m_ = 0.0;
  derivative_m_s_ = 0.0;
  u_ = 0.0;
  first_ = true;
  saturated_ = false;
  held_cycles_ = 0;
}

const char* AxialPid::switch_gains(const AxialPidGains& gains) {
  if (const char* why = validate(gains)) return why;
  const double e = prev_error_m_;
  // Choose the integrator so that −(k_p e + k_i I + k_d ė) equals the last output.
  if (gains.k_i_a_per_m_s != 0.0) {
    integral_m_s_ = (-u_ - gains.k_p_a_per_m * e - gains.k_d_a_s_per_m * derivative_m_s_) / gains.k_i_a_per_m_s;
  }
  gains_ = gains;
  return nullptr;
}

double AxialPid::update(double z_m, double z_ref_m) {
  const double ts = gains_.sample_time_s * (1 + held_cycles_);  // time since the last measurement
  held_cycles_ = 0;
  const double e = z_m - z_ref_m;
  if (first_) {
    prev_error_m_ = e;
    first_ = false;
  }
  const double alpha = ts / (gains_.derivative_filter_s + ts);
  derivative_m_s_ += alpha * ((e - prev_error_m_) / ts - derivative_m_s_);
  prev_error_m_ = e;
  // Conditional integration: hold when saturated and the error would drive further into the limit.
  const bool pushing = saturated_ && ((u_ > 0.0 && e < 0.0) || (u_ < 0.0 && e > 0.0));
  if (!pushing) integral_m_s_ += ts * e;
  const double raw = -(gains_.k_p_a_per_m * e + gains_.k_i_a_per_m_s * integral_m_s_ + gains_.k_d_a_s_per_m * derivative_m_s_);
  u_ = std::clamp(raw, -current_limit_a_, current_limit_a_);
  saturated_ = u_ != raw;
  return u_;
}

bool AxialPid::finite() const {
  return std::isfinite(u_) && std::isfinite(integral_m_s_) && std::isfinite(derivative_m_s_);
}

}  // namespace rt::control
