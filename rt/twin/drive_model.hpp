#pragma once
/// @file
/// One simulated current-controlled drive: CiA 402 state machine, PI current loop in dq with
/// decoupling feed-forward, the winding model (paper eq. 9), computation delay, current and
/// voltage limits, overcurrent trip, and the inverter-off current collapse.
///
/// Per current sample T_c (DriveParameters::current_sample_time_s), with ω = electrical speed:
///   e = i_ref − i,   v = K_p·e + x_I + v_ff,   v_ff = [−ω·L̂·i_q,  ω·(L̂·i_d + ψ)]
///   |v| ≤ U_max (vector scaling); x_I += K_i·T_c·e only while v is not limited (anti-windup)
///   the voltage applied to the winding is v from `delay_samples` samples earlier (ZOH over T_c)
///   winding (9) with the cross terms held over the sample, solved exactly for the RL part:
///   i_d⁺ = a·i_d + b·(u_d + ω·L·i_q),  i_q⁺ = a·i_q + b·(u_q − ω·L·i_d − ω·ψ),
///   a = e^{−R·T_c/L}, b = (1 − a)/R.
/// K_p = 2π·f_bw·L̂ and K_i = 2π·f_bw·R̂ with the tuning values L̂, R̂ (pole-zero cancellation).
/// With the inverter off (not operation_enabled / quick stop) the freewheeling diodes drive each
/// phase current to zero at the full DC-link voltage: |i| decreases by U_max·T_c/L per sample.

#include <array>
#include <cstdint>

#include "rt/twin/cia402_state_machine.hpp"
#include "rt/twin/rig_sim_parameters.hpp"

namespace rt::twin {

class DriveModel {
 public:
  static constexpr int kMaxDelaySamples = 4;
  static constexpr std::uint16_t kErrorOvercurrent = 0x2310;

  DriveModel() = default;
  /// `single_axis`: axial drive, the b (q) channel is ignored and stays at zero current.
  DriveModel(const DriveParameters& parameters, bool single_axis);

  /// Latches the cycle's controlword and current references (A).
  void set_command(std::uint16_t controlword, double reference_a_a, double reference_b_a);
  /// Advances one current sample; `electrical_speed_rad_s` = p·Ω.
  void update(double electrical_speed_rad_s);
  void inject_fault(std::uint16_t error_code) { state_machine_.raise_fault(error_code); }
  /// A current-control failure (a current sensor that reads zero): while the inverter modulates,
  /// the full voltage U_max drives the a (d) axis, so the current rises at ≈ U_max/L until the
  /// drive's own overcurrent protection faults it (0x2310) or the inverter is switched off. The
  /// reported current is the true one, so the master sees the overcurrent on its way up.
  void inject_current_runaway() { runaway_ = true; }

  double current_a() const { return current_a_; }
  double current_b() const { return current_b_; }
  std::uint16_t statusword() const { return state_machine_.statusword(); }
  std::uint16_t error_code() const { return state_machine_.error_code(); }
  Cia402State state() const { return state_machine_.state(); }
  const DriveParameters& parameters() const { return parameters_; }

  /// Test support: sets the winding currents directly (PI integrator set to hold them).
  void set_currents(double current_a, double current_b);

  /// Linear state for the twin's linearisation: [i_a, i_b, x_Ia, x_Ib, delay line a, delay line b].
  int linear_state_size() const { return 4 + 2 * parameters_.delay_samples; }
  void pack_linear_state(double* out) const;
  void unpack_linear_state(const double* in);

 private:
  void collapse_currents();

  DriveParameters parameters_{};
  bool single_axis_ = false;
  bool runaway_ = false;
  Cia402StateMachine state_machine_{};
  double kp_v_per_a_ = 0.0;
  double ki_v_per_as_ = 0.0;
  double decay_ = 0.0;          // a = e^{-R T/L}
  double input_gain_ = 0.0;     // b = (1-a)/R
  double collapse_step_a_ = 0.0;
  double reference_a_ = 0.0;
  double reference_b_ = 0.0;
  double current_a_ = 0.0;
  double current_b_ = 0.0;
  double integral_a_ = 0.0;
  double integral_b_ = 0.0;
  std::array<double, kMaxDelaySamples> delay_a_{};  // [0] = newest command
  std::array<double, kMaxDelaySamples> delay_b_{};
};

}  // namespace rt::twin
