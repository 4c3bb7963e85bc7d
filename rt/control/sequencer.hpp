#pragma once
/// @file
/// The rig's state machine and reference generator:
///
///   landed ─lift─► lifting ─(in band for arrive_hold_s)─► levitating ─rotate─► rotating ─stop (speed≈0)─► levitating
///                                                          levitating ─identify─► identifying ─end─► levitating
///   lifting | levitating ─land─► landing ─(ramp done + hold, or backup contact)─► landed
///   any ─trip─► tripped ─reset─► landed
///
/// Every request returns nullptr when accepted or a static string saying why it was refused; a refused
/// request changes nothing. The reference is at the sensors (4 radial positions, m). Lift-up uses a step
/// to the centre (as the paper) or a linear ramp from the resting position over `ramp_time_s`; landing
/// ramps the reference back to the resting position recorded at lift-off, then switches the currents off.

#include <cstdint>

#include "rt/control/radial_controller.hpp"
#include "rt/control/rig_state.hpp"

namespace rt::control {

enum class LiftProfile : std::uint8_t { step = 0, ramp = 1 };

struct SequencerConfig {
  double lift_timeout_s = 2.0;          ///< lifting must reach the band within this time, else trip
  double arrive_band_m = 20e-6;         ///< |y − r_final| per channel to count as arrived
  double arrive_hold_s = 0.02;          ///< time in band before `levitating`
  double landing_time_s = 0.2;          ///< ramp time of the landing reference
  double landing_hold_s = 0.02;         ///< hold at the resting position before currents off
  double stop_speed_rad_s = 1.0;        ///< below this, a stopping rotation returns to `levitating`
  double max_speed_rad_s = 3200.0;      ///< rotate requests above this are refused (≈ 30 000 r/min)
  double max_ramp_time_s = 10.0;        ///< lift ramp times above this are refused
};

class Sequencer {
 public:
  explicit Sequencer(const SequencerConfig& config = {}) : config_(config) {}

  RigState state() const { return state_; }
  const SequencerConfig& config() const { return config_; }
  void set_config(const SequencerConfig& config) { config_ = config; }

  /// landed → lifting. `resting_m`: the sensor positions now (the rotor on the backup bearings).
  const char* request_lift(LiftProfile profile, double ramp_time_s, const RadialVector& resting_m);
  /// Why request_lift would refuse these arguments now (nullptr: it would lift); changes nothing,
  /// so a caller can check the lift before an effect that must not happen without it.
  const char* lift_refusal(LiftProfile profile, double ramp_time_s, const RadialVector& resting_m) const;
  /// lifting | levitating → landing.
  const char* request_land();
  /// levitating | rotating → rotating at `speed_rad_s` (> 0; a new speed while rotating is accepted).
  const char* request_rotate(double speed_rad_s);
  /// rotating: speed reference to 0; returns to levitating when the speed is below stop_speed_rad_s.
  const char* request_stop_rotation();
  /// rotating: as stop_rotation, but without torque: the rotor coasts down (the torque drive is
  /// unavailable). A later rotate or stop_rotation request takes the speed loop back.
  void coast();
  /// True while a rotation coasts down without torque.
  bool coasting() const { return coasting_; }
  /// levitating → identifying.
  const char* request_identify_begin();
  /// identifying → levitating.
  const char* request_identify_end();
  /// tripped → landed.
  const char* request_reset();
  /// Anything → tripped (always accepted).
  void trip();

  /// Advances timers and automatic transitions by one cycle. `y_m` measured positions, `speed_rad_s`
  /// measured speed, `backup_contact` rotor touching a backup bearing. Returns true if the lift-up timed
  /// out (the caller trips with `lift_timeout`).
  bool update(double dt_s, const RadialVector& y_m, double speed_rad_s, bool backup_contact);

  /// Radial position reference at the sensors, m.
  const RadialVector& reference() const { return reference_; }
  /// Speed reference of the D-end torque drive, rad/s (0 unless rotating).
  double speed_reference() const { return speed_ref_rad_s_; }
  /// Time spent in the current state, s.
  double time_in_state() const { return time_in_state_s_; }

 private:
  void enter(RigState s);

  SequencerConfig config_;
  RigState state_ = RigState::landed;
  LiftProfile profile_ = LiftProfile::step;
  double ramp_time_s_ = 0.0;
  double time_in_state_s_ = 0.0;
  double in_band_s_ = 0.0;
  double speed_ref_rad_s_ = 0.0;
  bool stopping_ = false;
  bool coasting_ = false;
  RadialVector resting_m_ = RadialVector::Zero();
  RadialVector target_m_ = RadialVector::Zero();
  RadialVector reference_ = RadialVector::Zero();
  RadialVector landing_start_m_ = RadialVector::Zero();
};

}  // namespace rt::control
