#include "rt/control/sequencer.hpp"

#include <algorithm>
#include <cmath>

namespace rt::control {

void Sequencer::enter(RigState s) {
  if (s != RigState::rotating) coasting_ = false;
  state_ = s;
  time_in_state_s_ = 0.0;
  in_band_s_ = 0.0;
}

const char* Sequencer::lift_refusal(LiftProfile profile, double ramp_time_s, const RadialVector& resting_m) const {
  if (state_ == RigState::tripped) return "tripped: reset first";
  if (state_ != RigState::landed) return "lift-up only from landed";
  if (profile == LiftProfile::ramp && !(ramp_time_s > 0.0 && ramp_time_s <= config_.max_ramp_time_s))
    return "ramp_time_s must be in (0, max_ramp_time_s]";
  if (!resting_m.allFinite()) return "resting position not finite";
  return nullptr;
}

const char* Sequencer::request_lift(LiftProfile profile, double ramp_time_s, const RadialVector& resting_m) {
  if (const char* why = lift_refusal(profile, ramp_time_s, resting_m)) return why;
  profile_ = profile;
  ramp_time_s_ = profile == LiftProfile::ramp ? ramp_time_s : 0.0;
  resting_m_ = resting_m;
  target_m_.setZero();
  reference_ = profile == LiftProfile::step ? target_m_ : resting_m_;
  speed_ref_rad_s_ = 0.0;
  enter(RigState::lifting);
  return nullptr;
}

const char* Sequencer::request_land() {
  switch (state_) {
    case RigState::lifting:
    case RigState::levitating:
      landing_start_m_ = reference_;
      enter(RigState::landing);
      return nullptr;
    case RigState::landed: return "already landed";
    case RigState::identifying: return "identification running: end it first";
    case RigState::rotating: return "rotating: stop rotation first";
    case RigState::landing: return "already landing";
    case RigState::tripped: return "tripped: reset first";
  }
  return "unknown state";
}

const char* Sequencer::request_rotate(double speed_rad_s) {
  if (!(std::isfinite(speed_rad_s) && speed_rad_s > 0.0)) return "speed_rad_s must be > 0";
  if (speed_rad_s > config_.max_speed_rad_s) return "speed_rad_s above max_speed_rad_s";
  if (state_ == RigState::rotating) {
    speed_ref_rad_s_ = speed_rad_s;
    stopping_ = false;
    coasting_ = false;
    return nullptr;
  }
  if (state_ != RigState::levitating) {
    if (state_ == RigState::tripped) return "tripped: reset first";
    if (state_ == RigState::identifying) return "identification running: end it first";
    return "rotation only while levitating";
  }
  speed_ref_rad_s_ = speed_rad_s;
  stopping_ = false;
  enter(RigState::rotating);
  return nullptr;
}

const char* Sequencer::request_stop_rotation() {
  if (state_ != RigState::rotating) return "not rotating";
  speed_ref_rad_s_ = 0.0;
  stopping_ = true;
  coasting_ = false;
  return nullptr;
}

void Sequencer::coast() {
  if (state_ != RigState::rotating) return;
  speed_ref_rad_s_ = 0.0;
  stopping_ = true;
  coasting_ = true;
}

const char* Sequencer::request_identify_begin() {
  if (state_ == RigState::identifying) return "identification already running";
  if (state_ != RigState::levitating) return "identification only while levitating (not rotating)";
  enter(RigState::identifying);
  return nullptr;
}

const char* Sequencer::request_identify_end() {
  if (state_ != RigState::identifying) return "no identification running";
  enter(RigState::levitating);
  return nullptr;
}

const char* Sequencer::request_reset() {
  if (state_ != RigState::tripped) return "reset only from tripped";
  reference_ = resting_m_;
  enter(RigState::landed);
  return nullptr;
}

void Sequencer::trip() {
  speed_ref_rad_s_ = 0.0;
  stopping_ = false;
  coasting_ = false;
  enter(RigState::tripped);
}

bool Sequencer::update(double dt_s, const RadialVector& y_m, double speed_rad_s, bool backup_contact) {
  time_in_state_s_ += dt_s;
  switch (state_) {
    case RigState::lifting: {
      if (profile_ == LiftProfile::ramp) {
        const double f = std::min(1.0, time_in_state_s_ / ramp_time_s_);
        reference_ = resting_m_ + f * (target_m_ - resting_m_);
      }
      const bool ramp_done = profile_ == LiftProfile::step || time_in_state_s_ >= ramp_time_s_;
      const bool in_band = (y_m - target_m_).cwiseAbs().maxCoeff() <= config_.arrive_band_m;
      in_band_s_ = (ramp_done && in_band) ? in_band_s_ + dt_s : 0.0;
      if (in_band_s_ >= config_.arrive_hold_s) {
        reference_ = target_m_;
        enter(RigState::levitating);
        return false;
      }
      return time_in_state_s_ > config_.lift_timeout_s + ramp_time_s_;
    }
    case RigState::landing: {
      const double f = std::min(1.0, time_in_state_s_ / config_.landing_time_s);
      reference_ = landing_start_m_ + f * (resting_m_ - landing_start_m_);
      if (f >= 1.0) in_band_s_ += dt_s;
      if (in_band_s_ >= config_.landing_hold_s || (backup_contact && f > 0.5)) {
        reference_ = resting_m_;
        enter(RigState::landed);
      }
      return false;
    }
    case RigState::rotating:
      if (stopping_ && std::abs(speed_rad_s) < config_.stop_speed_rad_s) {
        stopping_ = false;
        enter(RigState::levitating);
      }
      return false;
    default:
      return false;
  }
}

}  // namespace rt::control
