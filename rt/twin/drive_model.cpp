#include "rt/twin/drive_model.hpp"

#include <algorithm>
#include <cmath>

namespace rt::twin {

DriveModel::DriveModel(const DriveParameters& p, bool single_axis) : parameters_(p), single_axis_(single_axis) {
  const double omega_bw = 2.0 * 3.14159265358979323846 * p.current_loop_bandwidth_hz;
  kp_v_per_a_ = omega_bw * p.tuning_inductance_h;
  ki_v_per_as_ = omega_bw * p.tuning_resistance_ohm;
  decay_ = std::exp(-p.winding_resistance_ohm * p.current_sample_time_s / p.winding_inductance_h);
  input_gain_ = (1.0 - decay_) / p.winding_resistance_ohm;
  collapse_step_a_ = p.voltage_limit_v * p.current_sample_time_s / p.winding_inductance_h;
}

void DriveModel::set_command(std::uint16_t controlword, double reference_a_a, double reference_b_a) {
  state_machine_.on_controlword(controlword);
  reference_a_ = std::isfinite(reference_a_a) ? reference_a_a : 0.0;
  reference_b_ = (single_axis_ || !std::isfinite(reference_b_a)) ? 0.0 : reference_b_a;
}

void DriveModel::collapse_currents() {
  auto toward_zero = [this](double i) {
    const double magnitude = std::max(0.0, std::abs(i) - collapse_step_a_);
    return std::copysign(magnitude, i);
  };
  current_a_ = toward_zero(current_a_);
  current_b_ = toward_zero(current_b_);
  integral_a_ = integral_b_ = 0.0;
  delay_a_.fill(0.0);
  delay_b_.fill(0.0);
}

void DriveModel::update(double omega_e) {
  const Cia402State state = state_machine_.state();
  if (state != Cia402State::operation_enabled && state != Cia402State::quick_stop_active) {
    runaway_ = false;  // the inverter stopped modulating
    collapse_currents();
    return;
  }
  double ref_a = reference_a_;
  double ref_b = reference_b_;
  if (state == Cia402State::quick_stop_active) {
    ref_a = ref_b = 0.0;
    if (std::abs(current_a_) + std::abs(current_b_) < 0.01 * parameters_.current_limit_a) {
      state_machine_.quick_stop_complete();
      collapse_currents();
      return;
    }
  }
  // Squared norms: std::hypot's overflow care costs more than the whole winding update.
  const double ref_norm_sq = ref_a * ref_a + ref_b * ref_b;
  const double limit = parameters_.current_limit_a;
  if (ref_norm_sq > limit * limit) {
    const double scale = limit / std::sqrt(ref_norm_sq);
    ref_a *= scale;
    ref_b *= scale;
  }
  const double psi = parameters_.pm_flux_linkage_wb;
  const double l_hat = parameters_.tuning_inductance_h;
  const double error_a = ref_a - current_a_;
  const double error_b = single_axis_ ? 0.0 : ref_b - current_b_;
  double v_a = kp_v_per_a_ * error_a + integral_a_;
  double v_b = kp_v_per_a_ * error_b + integral_b_;
  if (!single_axis_) {
    v_a += -omega_e * l_hat * current_b_;
    v_b += omega_e * (l_hat * current_a_ + psi);
  }
  if (runaway_) {
    v_a = parameters_.voltage_limit_v;
    v_b = 0.0;
  }
  const double v_norm_sq = v_a * v_a + v_b * v_b;
  const double v_max = parameters_.voltage_limit_v;
  const bool limited = v_norm_sq > v_max * v_max;
  if (limited) {
    const double scale = v_max / std::sqrt(v_norm_sq);
    v_a *= scale;
    v_b *= scale;
  } else {
    integral_a_ += ki_v_per_as_ * parameters_.current_sample_time_s * error_a;
    integral_b_ += ki_v_per_as_ * parameters_.current_sample_time_s * error_b;
  }
  // Delay line: the applied voltage is the command from delay_samples samples ago.
  const int d = parameters_.delay_samples;
  double u_a = v_a;
  double u_b = v_b;
  if (d > 0) {
    u_a = delay_a_[static_cast<std::size_t>(d - 1)];
    u_b = delay_b_[static_cast<std::size_t>(d - 1)];
    for (int k = d - 1; k > 0; --k) {
      delay_a_[static_cast<std::size_t>(k)] = delay_a_[static_cast<std::size_t>(k - 1)];
      delay_b_[static_cast<std::size_t>(k)] = delay_b_[static_cast<std::size_t>(k - 1)];
    }
    delay_a_[0] = v_a;
    delay_b_[0] = v_b;
  }
  const double l = parameters_.winding_inductance_h;
  const double i_a = current_a_;
  const double i_b = current_b_;
  if (single_axis_) {
    current_a_ = decay_ * i_a + input_gain_ * u_a;
  } else {
    current_a_ = decay_ * i_a + input_gain_ * (u_a + omega_e * l * i_b);
    current_b_ = decay_ * i_b + input_gain_ * (u_b - omega_e * l * i_a - omega_e * psi);
  }
  const double trip = parameters_.overcurrent_trip_a;
  if (current_a_ * current_a_ + current_b_ * current_b_ > trip * trip) {
    state_machine_.raise_fault(kErrorOvercurrent);
    runaway_ = false;
  }
}

void DriveModel::set_currents(double current_a, double current_b) {
  current_a_ = current_a;
  current_b_ = single_axis_ ? 0.0 : current_b;
  reference_a_ = current_a_;
  reference_b_ = current_b_;
  // The integrator holds the steady-state voltage R·i (at standstill).
  integral_a_ = parameters_.winding_resistance_ohm * current_a_;
  integral_b_ = parameters_.winding_resistance_ohm * current_b_;
  delay_a_.fill(integral_a_);
  delay_b_.fill(integral_b_);
}

void DriveModel::pack_linear_state(double* out) const {
  out[0] = current_a_;
  out[1] = current_b_;
  out[2] = integral_a_;
  out[3] = integral_b_;
  for (int k = 0; k < parameters_.delay_samples; ++k) {
    out[4 + k] = delay_a_[static_cast<std::size_t>(k)];
    out[4 + parameters_.delay_samples + k] = delay_b_[static_cast<std::size_t>(k)];
  }
}

void DriveModel::unpack_linear_state(const double* in) {
  current_a_ = in[0];
  current_b_ = in[1];
  integral_a_ = in[2];
  integral_b_ = in[3];
  for (int k = 0; k < parameters_.delay_samples; ++k) {
    delay_a_[static_cast<std::size_t>(k)] = in[4 + k];
    delay_b_[static_cast<std::size_t>(k)] = in[4 + parameters_.delay_samples + k];
  }
}

}  // namespace rt::twin
