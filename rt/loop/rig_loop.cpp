#include "rt/loop/rig_loop.hpp"

#include <algorithm>
#include <cmath>

namespace rt::loop {

namespace {
// sqrt(x² + y²) without std::hypot's overflow protection (slow, and these are µm and A)
inline double magnitude(double x, double y) { return std::sqrt(x * x + y * y); }
}  // namespace

using bus::DriveIndex;
using control::RigState;
using control::TripCause;

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr std::size_t idx(DriveIndex d) { return static_cast<std::size_t>(d); }
constexpr std::size_t kAxial = idx(DriveIndex::axial);
constexpr std::size_t kLevD = idx(DriveIndex::levitation_d);
constexpr std::size_t kLevNd = idx(DriveIndex::levitation_nd);
constexpr std::size_t kTorqueD = idx(DriveIndex::torque_d);

double wrap_pi(double a) {
  while (a > kPi) a -= 2.0 * kPi;
  while (a < -kPi) a += 2.0 * kPi;
  return a;
}

/// Into [0, 2π), the encoder's range.
double wrap_turn(double a) {
  while (a >= 2.0 * kPi) a -= 2.0 * kPi;
  while (a < 0.0) a += 2.0 * kPi;
  return a;
}
}  // namespace

const char* to_string(CommandType type) {
  switch (type) {
    case CommandType::lift: return "lift";
    case CommandType::land: return "land";
    case CommandType::trip: return "trip";
    case CommandType::rotate: return "rotate";
    case CommandType::stop_rotation: return "stop_rotation";
    case CommandType::identify_begin: return "identify_begin";
    case CommandType::identify_end: return "identify_end";
    case CommandType::reset: return "reset";
    case CommandType::load_gains: return "load_gains";
  }
  return "unknown";
}

const char* to_string(EventKind kind) {
  switch (kind) {
    case EventKind::state_changed: return "state_changed";
    case EventKind::trip: return "trip";
    case EventKind::touchdown: return "touchdown";
    case EventKind::gains_switched: return "gains_switched";
    case EventKind::capture_frozen: return "capture_frozen";
    case EventKind::drive_fault: return "drive_fault";
    case EventKind::torque_off: return "torque_off";
  }
  return "unknown";
}

const char* to_string(OverrunPolicy policy) {
  switch (policy) {
    case OverrunPolicy::by_plant_time: return "by_plant_time";
    case OverrunPolicy::trip: return "trip";
    case OverrunPolicy::count_only: return "count_only";
  }
  return "unknown";
}

RigLoop::RigLoop(const LoopConfig& config, bus::Bus& bus)
    : config_(config),
      bus_(bus),
      sequencer_(config.sequencer),
      supervisor_(config.supervisor),
      speed_estimator_(2.0 * kPi / bus::kEncoderCountsPerRev, config.speed_filter_s, config.sample_time_s),
      commands_(config.command_capacity),
      results_(config.command_capacity * 4),
      events_(config.event_capacity),
      telemetry_(config.telemetry_capacity),
      recorder_(config.pretrigger_samples, config.posttrigger_samples, config.capture_slots) {
  overruns_trip_ = config.overrun_policy == OverrunPolicy::trip ||
                   (config.overrun_policy == OverrunPolicy::by_plant_time &&
                    bus.plant_time() == bus::PlantTime::continuous);
  radial_.set_current_limit(config.radial_current_limit_a);
  axial_.set_current_limit(config.axial_current_limit_a);
  for (auto& a : a_sync_amp_) a.store(0.0);
  for (auto& a : a_sync_radius_) a.store(0.0);
  for (auto& d : outputs_.drives) d.controlword = bus::controlword::shutdown;
}

control::GainCheck RigLoop::load_initial_gains(const control::RadialGainSet& radial,
                                               const control::AxialPidGains& axial, std::uint32_t gain_set_id) {
  if (const char* why = control::validate(axial)) return {false, why};
  const control::GainCheck check = radial_.load(radial);
  if (!check.ok) return check;
  axial_.set_gains(axial);
  axial_loaded_ = true;
  a_gain_set_id_.store(gain_set_id, std::memory_order_relaxed);
  return check;
}

bool RigLoop::drive_enabled(std::size_t drive) const {
  return (inputs_.drives[drive].statusword & bus::statusword::mask_long) == bus::statusword::operation_enabled;
}

std::uint16_t RigLoop::controlword_for(std::size_t drive, bool want_enabled) const {
  const std::uint16_t status = inputs_.drives[drive].statusword;
  if ((status & bus::statusword::mask_short) == bus::statusword::fault) {
    // Fault reset needs a rising edge of bit 7: 0x00 then 0x80.
    return fault_reset_cycles_ == 1 ? bus::controlword::fault_reset : bus::controlword::disable_voltage;
  }
  if (!want_enabled) return bus::controlword::shutdown;
  const std::uint16_t s_short = status & bus::statusword::mask_short;
  const std::uint16_t s_long = status & bus::statusword::mask_long;
  if (s_short == bus::statusword::switch_on_disabled) return bus::controlword::shutdown;
  if (s_long == bus::statusword::ready_to_switch_on) return bus::controlword::switch_on;
  return bus::controlword::enable_operation;  // switched_on or operation_enabled
}

void RigLoop::decode_inputs() {
  const auto& s = inputs_.sensors;
  for (int i = 0; i < 4; ++i) y_m_(i) = bus::nanometres_to_metres(s.position_nm[i]);
  z_m_ = bus::nanometres_to_metres(s.position_nm[static_cast<int>(bus::PositionChannel::z)]);
  angle_rad_ = bus::encoder_counts_to_radians(s.encoder_counts);
  if (have_angle_) {
    speed_rad_s_ = speed_estimator_.update(wrap_pi(angle_rad_ - prev_angle_rad_));
  }
  have_angle_ = true;
  for (std::size_t d = 0; d < bus::kDriveCount; ++d) {
    const double a = bus::milliamps_to_amps(inputs_.drives[d].current_a_ma);
    const double b = bus::milliamps_to_amps(inputs_.drives[d].current_b_ma);
    current_mag_a_[d] = magnitude(a, b);
  }
  meas_dq_[0] = {bus::milliamps_to_amps(inputs_.drives[kLevD].current_a_ma),
                 bus::milliamps_to_amps(inputs_.drives[kLevD].current_b_ma)};
  meas_dq_[1] = {bus::milliamps_to_amps(inputs_.drives[kLevNd].current_a_ma),
                 bus::milliamps_to_amps(inputs_.drives[kLevNd].current_b_ma)};
  axial_meas_a_ = bus::milliamps_to_amps(inputs_.drives[kAxial].current_a_ma);
}

bool RigLoop::any_drive_faulted() const {
  for (std::size_t d = 0; d < bus::kDriveCount; ++d)
    if (drive_faulted(d)) return true;
  return false;
}

bool RigLoop::carrying_drive_faulted() const {
  for (std::size_t d = 0; d < bus::kDriveCount; ++d)
    if (bus::carries_rotor(static_cast<DriveIndex>(d)) && drive_faulted(d)) return true;
  return false;
}

void RigLoop::track_drive_faults() {
  for (std::size_t d = 0; d < bus::kDriveCount; ++d) {
    const bus::DriveInputs& in = inputs_.drives[d];
    seen_words_[d] = drive_words(d);
    const bool fault = bus::drive_in_fault(in.statusword, in.error_code);
    // A fault state without an error code reads as CiA 301's generic error 0x1000.
    const std::uint16_t code = fault ? (in.error_code != 0 ? in.error_code : std::uint16_t{0x1000}) : std::uint16_t{0};
    const bool rising = fault && !drive_faulted(d);
    fault_bit_[d] = fault;
    fault_code_[d] = code;
    a_drive_error_codes_[d].store(code, std::memory_order_relaxed);
    if (rising) push_event(EventKind::drive_fault, sequencer_.state(), TripCause::none, static_cast<std::uint8_t>(d), code);
  }
}

void RigLoop::push_event(EventKind kind, RigState previous, TripCause cause, std::uint8_t drive,
                         std::uint16_t error_code) {
  Event e;
  e.kind = kind;
  e.cycle = sample_.cycle;
  e.time_s = sample_.time_s;
  e.state = sequencer_.state();
  e.previous = previous;
  e.cause = cause;
  e.gain_set_id = a_gain_set_id_.load(std::memory_order_relaxed);
  e.drive = drive;
  e.error_code = error_code;
  events_.try_push(e);
}

void RigLoop::trip(TripCause cause, std::uint64_t cycle, std::uint8_t drive) {
  const RigState previous = sequencer_.state();
  sequencer_.trip();
  radial_.reset();
  axial_.reset();
  controllers_running_ = false;
  speed_integral_a_ = 0.0;
  torque_q_a_ = 0.0;
  speed_ref_ramped_rad_s_ = 0.0;
  a_trips_.fetch_add(1, std::memory_order_relaxed);
  a_last_cause_.store(static_cast<std::uint8_t>(cause), std::memory_order_relaxed);
  a_last_trip_cycle_.store(cycle, std::memory_order_relaxed);
  a_last_trip_drive_.store(drive, std::memory_order_relaxed);
  push_event(EventKind::trip, previous, cause, drive, drive != bus::kNoDrive ? fault_code_[drive] : std::uint16_t{0});
}

const char* RigLoop::apply_reset() {
  if (sequencer_.state() == RigState::tripped) {
    const char* why = sequencer_.request_reset();
    if (why) return why;
    supervisor_.reset_counters();
  } else if (!any_drive_faulted()) {
    return "nothing to reset: not tripped and no drive in fault";
  }
  fault_reset_cycles_ = 3;  // a rising edge of bit 7 to every drive in fault (controlword_for)
  return nullptr;
}

const char* RigLoop::load_gains(const Command& c, RigState before) {
  if (c.has_axial) {
    if (const char* a = control::validate(c.axial)) return a;
  }
  const bool running = controllers_running_;
  const control::GainCheck check = running ? radial_.switch_gains(c.radial) : radial_.load(c.radial);
  if (!check.ok) return check.reason;
  if (c.has_axial) {
    if (running && axial_loaded_) axial_.switch_gains(c.axial);
    else axial_.set_gains(c.axial);
    axial_loaded_ = true;
  }
  a_gain_set_id_.store(c.gain_set_id, std::memory_order_relaxed);
  gain_switch_flag_ = true;
  push_event(EventKind::gains_switched, before, TripCause::none);
  return nullptr;
}

void RigLoop::apply_command(const Command& c, std::uint64_t cycle) {
  const RigState before = sequencer_.state();
  const char* why = nullptr;
  switch (c.type) {
    case CommandType::lift:
      why = sequencer_.lift_refusal(c.profile, c.ramp_time_s, y_m_);
      if (!why && before == RigState::landed && carrying_drive_faulted())
        why = "a drive that carries the rotor is in fault: reset first";
      if (!why && c.with_gains) why = load_gains(c, before);
      if (!why && !radial_.loaded()) why = "no radial gain set loaded";
      if (!why && !axial_loaded_) why = "no axial gains loaded";
      if (!why) why = sequencer_.request_lift(c.profile, c.ramp_time_s, y_m_);
      break;
    case CommandType::land: why = sequencer_.request_land(); break;
    case CommandType::trip:
      trip(TripCause::commanded, cycle);
      break;
    case CommandType::rotate:
      if ((before == RigState::levitating || before == RigState::rotating) && drive_faulted(kTorqueD))
        why = "torque_d drive in fault: reset it first";
      else why = sequencer_.request_rotate(c.speed_rad_s);
      break;
    case CommandType::stop_rotation:
      if (before == RigState::rotating && drive_faulted(kTorqueD))
        why = "torque_d drive in fault: the rotor coasts down (reset the drive to brake it)";
      else why = sequencer_.request_stop_rotation();
      break;
    case CommandType::identify_begin: why = sequencer_.request_identify_begin(); break;
    case CommandType::identify_end: why = sequencer_.request_identify_end(); break;
    case CommandType::reset: why = apply_reset(); break;
    case CommandType::load_gains: why = load_gains(c, before); break;
  }
  CommandResult r;
  r.sequence = c.sequence;
  r.accepted = why == nullptr;
  r.reason = why;
  r.cycle = cycle;
  results_.try_push(r);
  if (sequencer_.state() != before && c.type != CommandType::trip)
    push_event(EventKind::state_changed, before, TripCause::none);
}

void RigLoop::update_sync(double angle_rad) {
  const bool rotating = sequencer_.state() == RigState::rotating;
  const double ref = sequencer_.speed_reference();
  const bool settled = rotating && ref > 0.0 &&
                       std::abs(speed_rad_s_ - ref) < config_.sync_settle_fraction * ref &&
                       std::abs(speed_ref_ramped_rad_s_ - ref) < 1e-9;
  if (!settled) {
    sync_re_total_.fill(0.0);
    sync_im_total_.fill(0.0);
    sync_samples_total_ = 0;
    sync_revs_ = 0;
    sync_rev_valid_ = false;
    sync_re_rev_.fill(0.0);
    sync_im_rev_.fill(0.0);
    sync_samples_rev_ = 0;
    return;
  }
  // A wrap of the encoder angle closes one revolution; only whole revolutions are averaged.
  if (angle_rad < prev_angle_rad_ - kPi) {
    if (sync_rev_valid_ && sync_samples_rev_ > 0) {
      for (int i = 0; i < 4; ++i) {
        sync_re_total_[i] += sync_re_rev_[i];
        sync_im_total_[i] += sync_im_rev_[i];
      }
      sync_samples_total_ += sync_samples_rev_;
      ++sync_revs_;
      const double scale = 2.0 / static_cast<double>(sync_samples_total_);
      for (int i = 0; i < 4; ++i) sync_.amplitude_m[i] = scale * magnitude(sync_re_total_[i], sync_im_total_[i]);
      for (int e = 0; e < 2; ++e) {
        const double ax = sync_.amplitude_m[2 * e], ay = sync_.amplitude_m[2 * e + 1];
        sync_.radius_m[e] = std::sqrt(0.5 * (ax * ax + ay * ay));
      }
      sync_.revolutions = sync_revs_;
      for (int i = 0; i < 4; ++i) a_sync_amp_[i].store(sync_.amplitude_m[i], std::memory_order_relaxed);
      for (int e = 0; e < 2; ++e) a_sync_radius_[e].store(sync_.radius_m[e], std::memory_order_relaxed);
      a_sync_revs_.store(sync_revs_, std::memory_order_relaxed);
    }
    sync_rev_valid_ = true;  // a revolution starting at a wrap is whole
    sync_re_rev_.fill(0.0);
    sync_im_rev_.fill(0.0);
    sync_samples_rev_ = 0;
  }
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  for (int i = 0; i < 4; ++i) {
    sync_re_rev_[i] += y_m_(i) * c;
    sync_im_rev_[i] -= y_m_(i) * s;
  }
  ++sync_samples_rev_;
}

void RigLoop::cycle(const CycleTiming& timing) {
  const double dt = config_.sample_time_s;
  std::uint32_t flags = 0;

  // 1. read (and write last cycle's outputs). Inputs are new only when the exchange is ok; on a bad
  // exchange the loop rides on its last measurement and its model (below) instead of on stale data.
  bus_status_ = bus_.exchange(outputs_, inputs_);
  inputs_fresh_ = bus_status_ == bus::BusStatus::ok;
  if (inputs_fresh_) {
    decode_inputs();
    if (drive_words_changed()) track_drive_faults();
  } else {
    flags |= telemetry::flag::bus_error;
    angle_rad_ = wrap_turn(angle_rad_ + speed_rad_s_ * dt);  // dead reckoning until the encoder is back
  }
  sample_.cycle = timing.cycle;
  sample_.time_s = timing.time_s;

  // backup-bearing contact with hysteresis; a rising edge is a touchdown (judged on new inputs only:
  // before the first ones arrive the loop knows no position)
  double max_radius = 0.0;
  for (int e = 0; e < 2; ++e) max_radius = std::max(max_radius, magnitude(y_m_(2 * e), y_m_(2 * e + 1)));
  const double clearance = config_.supervisor.clearance_m;
  bool touchdown = false;
  if (inputs_fresh_) {
    if (!contact_known_) {
      // a rotor already resting on the backup bearings at start is not a touchdown
      in_contact_ = max_radius >= config_.contact_fraction * clearance;
      contact_known_ = true;
    } else if (!in_contact_ && max_radius >= config_.contact_fraction * clearance) {
      in_contact_ = true;
      touchdown = true;
    } else if (in_contact_ && max_radius < config_.contact_release_fraction * clearance) {
      in_contact_ = false;
    }
  }
  if (in_contact_) flags |= telemetry::flag::backup_contact;
  if (touchdown) a_touchdowns_.fetch_add(1, std::memory_order_relaxed);

  if (timing.overruns > 0) {
    flags |= telemetry::flag::overrun;
    a_overruns_.fetch_add(timing.overruns, std::memory_order_relaxed);
  }
  if (timing.late) {
    flags |= telemetry::flag::late_wakeup;
    a_late_.fetch_add(1, std::memory_order_relaxed);
  }
  if (timing.wake_latency_ns > a_max_latency_ns_.load(std::memory_order_relaxed))
    a_max_latency_ns_.store(timing.wake_latency_ns, std::memory_order_relaxed);

  // 2. supervise
  bool tripped_now = false;
  RigState state = sequencer_.state();
  if (state != RigState::tripped) {
    control::SupervisorInputs in;
    in.state = state;
    in.bus_status = bus_status_;
    for (int i = 0; i < 4; ++i) in.position_m[i] = y_m_(i);
    in.axial_position_m = z_m_ - config_.axial_reference_m;
    in.current_magnitude_a = current_mag_a_;
    // Per-drive policy: a fault of a drive that carries the rotor trips while currents flow; the
    // torque drives never trip (their fault stops the torque below and the rotor coasts).
    const bool on = control::currents_enabled(state);
    in.drive_enabled = {on, on, on, false, false};
    for (std::size_t d = 0; d < bus::kDriveCount; ++d) {
      in.statusword[d] = inputs_.drives[d].statusword;
      in.error_code[d] = inputs_.drives[d].error_code;
    }
    in.drive_operational = {drive_enabled(kAxial), drive_enabled(kLevD), drive_enabled(kLevNd), false, false};
    in.controllers_running = controllers_running_;
    in.sensor_status = inputs_.sensors.status;
    in.overrun = timing.overruns > 0;
    in.missed_deadlines = timing.overruns;
    in.overruns_can_trip = overruns_trip_;
    in.all_finite = y_m_.allFinite() && std::isfinite(z_m_) && radial_.finite() && axial_.finite() &&
                    std::isfinite(speed_rad_s_);
    in.speed_rad_s = speed_rad_s_;
    const TripCause cause = supervisor_.check(in);
    if (cause != TripCause::none) {
      trip(cause, timing.cycle, supervisor_.tripping_drive());
      tripped_now = true;
    }
  }

  // Torque drive unavailable while rotating (fault, or an overcurrent the drive did not catch):
  // stop the torque and let the rotor coast down, levitated.
  if (sequencer_.state() == RigState::rotating && !sequencer_.coasting()) {
    const bool fault = drive_faulted(kTorqueD);
    if (fault || current_mag_a_[kTorqueD] > config_.supervisor.overcurrent_a) {
      sequencer_.coast();
      push_event(EventKind::torque_off, RigState::rotating, fault ? TripCause::drive_fault : TripCause::overcurrent,
                 static_cast<std::uint8_t>(kTorqueD), fault_code_[kTorqueD]);
    }
  }

  // 3. sequence
  state = sequencer_.state();
  const bool timeout = sequencer_.update(dt, y_m_, speed_rad_s_, in_contact_);
  if (timeout) {
    trip(TripCause::lift_timeout, timing.cycle);
    tripped_now = true;
  } else if (sequencer_.state() != state) {
    push_event(EventKind::state_changed, state, TripCause::none);
  }
  state = sequencer_.state();

  // 4. control. The controllers start once the axial and both levitation drives are enabled, and
  // keep running through a short dropout of one of them (a slave out of OP: the drive is re-enabled
  // by the handshake below; the supervisor trips with drive_lost if it stays out).
  const bool want_on = control::currents_enabled(state);
  control::RadialVector u = control::RadialVector::Zero();
  double axial_a = 0.0;
  if (want_on) {
    if (!controllers_running_ && drive_enabled(kAxial) && drive_enabled(kLevD) && drive_enabled(kLevNd)) {
      radial_.initialise_from_measurement(y_m_);
      axial_.reset();
      sent_u_.setZero();
      controllers_running_ = true;
    }
    if (controllers_running_) {
      u = inputs_fresh_ ? radial_.update(y_m_, sequencer_.reference(), sent_u_)
                        : radial_.predict_without_measurement(sent_u_);
      axial_a = inputs_fresh_ ? axial_.update(z_m_, config_.axial_reference_m) : axial_.hold();
      if (radial_.saturated()) flags |= telemetry::flag::saturated;
    }
  } else {
    controllers_running_ = false;
  }

  // speed loop of the D-end torque drive
  const bool torque_on = state == RigState::rotating && !sequencer_.coasting();
  if (torque_on) {
    const double target = sequencer_.speed_reference();
    const double step = config_.speed_accel_rad_s2 * dt;
    speed_ref_ramped_rad_s_ += std::clamp(target - speed_ref_ramped_rad_s_, -step, step);
    if (inputs_fresh_) {  // without a new speed measurement the torque holds
      const double e = speed_ref_ramped_rad_s_ - speed_rad_s_;
      const double raw = config_.speed_kp_a_per_rad_s * e + config_.speed_ki_a_per_rad * speed_integral_a_;
      torque_q_a_ = std::clamp(raw, -config_.torque_current_limit_a, config_.torque_current_limit_a);
      if (torque_q_a_ == raw || (raw > torque_q_a_) != (e > 0.0)) speed_integral_a_ += e * dt;
    }
  } else {
    speed_ref_ramped_rad_s_ = state == RigState::rotating ? speed_rad_s_ : 0.0;  // coasting: resume from here
    speed_integral_a_ = 0.0;
    torque_q_a_ = 0.0;
  }
  if (inputs_fresh_) update_sync(angle_rad_);
  else sync_rev_valid_ = false;  // a revolution with missing samples is not averaged

  // 5. excite
  if (state == RigState::identifying && controllers_running_) {
    if (ExcitationHook* hook = excitation_.load(std::memory_order_acquire)) {
      ExcitationContext ctx;
      ctx.cycle = timing.cycle;
      ctx.time_s = timing.time_s;
      ctx.position_m = y_m_;
      ctx.axial_position_m = z_m_;
      ctx.current_ref_a = u;
      hook->add(ctx, u, axial_a);
      flags |= telemetry::flag::excitation_active;
    }
  }

  // 6. write: limit, xy → dq at the angle the rotor will have when the outputs take effect
  for (int e = 0; e < 2; ++e) {
    const double mag = magnitude(u(2 * e), u(2 * e + 1));
    if (mag > config_.radial_current_limit_a) {
      u.segment<2>(2 * e) *= config_.radial_current_limit_a / mag;
      flags |= telemetry::flag::saturated;
    }
  }
  if (!u.allFinite() || !std::isfinite(axial_a)) {
    u.setZero();
    axial_a = 0.0;
    if (!tripped_now && sequencer_.state() != RigState::tripped) trip(TripCause::non_finite, timing.cycle);
    tripped_now = true;
    state = sequencer_.state();
  }
  const double theta_e = electrical_angle(config_.frame, angle_rad_ + speed_rad_s_ * dt);
  std::array<DqPair, 2> ref_dq{};
  for (int e = 0; e < 2; ++e) ref_dq[e] = xy_to_dq({u(2 * e), u(2 * e + 1)}, theta_e);
  const bool on_now = control::currents_enabled(state) && controllers_running_;
  const bool want_drives = control::currents_enabled(state);
  if (fault_reset_cycles_ > 0) --fault_reset_cycles_;
  outputs_.drives[kAxial] = {controlword_for(kAxial, want_drives), bus::amps_to_milliamps(on_now ? axial_a : 0.0), 0};
  outputs_.drives[kLevD] = {controlword_for(kLevD, want_drives), bus::amps_to_milliamps(on_now ? ref_dq[0].d : 0.0),
                            bus::amps_to_milliamps(on_now ? ref_dq[0].q : 0.0)};
  outputs_.drives[kLevNd] = {controlword_for(kLevNd, want_drives), bus::amps_to_milliamps(on_now ? ref_dq[1].d : 0.0),
                             bus::amps_to_milliamps(on_now ? ref_dq[1].q : 0.0)};
  outputs_.drives[kTorqueD] = {controlword_for(kTorqueD, torque_on && want_drives), 0,
                               bus::amps_to_milliamps(torque_on && on_now ? torque_q_a_ : 0.0)};
  outputs_.drives[idx(DriveIndex::torque_nd)] = {controlword_for(idx(DriveIndex::torque_nd), false), 0, 0};
  // What the drives apply during the next cycle, as the estimator must see it: an end whose drive
  // is out of operation (a dropout being ridden through) carries no current.
  if (on_now) {
    sent_u_ = u;
    if (!drive_enabled(kLevD)) sent_u_.segment<2>(0).setZero();
    if (!drive_enabled(kLevNd)) sent_u_.segment<2>(2).setZero();
  } else {
    sent_u_.setZero();
  }
  sent_axial_a_ = on_now ? axial_a : 0.0;

  // 7. publish
  if (state == RigState::tripped) flags |= telemetry::flag::tripped;
  if (gain_switch_flag_) {
    flags |= telemetry::flag::gain_switch;
    gain_switch_flag_ = false;
  }
  for (int i = 0; i < 4; ++i) sample_.position_m[i] = y_m_(i);
  sample_.axial_position_m = z_m_;
  sample_.rotor_angle_rad = angle_rad_;
  sample_.speed_rad_s = speed_rad_s_;
  for (int e = 0; e < 2; ++e) {
    sample_.current_ref_dq_a[e] = {ref_dq[e].d, ref_dq[e].q};
    if (!on_now) sample_.current_ref_dq_a[e] = {0.0, 0.0};
    sample_.current_meas_dq_a[e] = {meas_dq_[e].d, meas_dq_[e].q};
  }
  sample_.axial_current_ref_a = sent_axial_a_;
  sample_.axial_current_meas_a = axial_meas_a_;
  sample_.torque_current_ref_q_a = torque_on ? torque_q_a_ : 0.0;
  const control::RadialVector& r = sequencer_.reference();
  for (int i = 0; i < 4; ++i) sample_.reference_m[i] = r(i);
  sample_.state = static_cast<std::uint8_t>(state);
  sample_.flags = flags;
  telemetry_.try_push(sample_);
  const std::uint64_t captures_before = recorder_.captures();
  recorder_.record(sample_, tripped_now ? telemetry::TriggerCause::trip
                            : touchdown ? telemetry::TriggerCause::backup_contact
                                        : telemetry::TriggerCause::none);
  if (recorder_.captures() != captures_before) push_event(EventKind::capture_frozen, state, TripCause::none);
  if (touchdown) push_event(EventKind::touchdown, state, TripCause::none);

  // 8. commands at the cycle boundary: a requested trip first, then the ring
  const std::uint64_t trip_requests = trip_requests_.load(std::memory_order_acquire);
  if (trip_requests != trips_applied_.load(std::memory_order_relaxed)) {
    trip(TripCause::commanded, timing.cycle);
    trip_applied_cycle_.store(timing.cycle, std::memory_order_release);
    trips_applied_.store(trip_requests, std::memory_order_release);
  }
  for (int k = 0; k < config_.commands_per_cycle; ++k) {
    Command c;
    if (!commands_.try_pop(c)) break;
    if (c.withdrawable) {
      std::uint64_t offered = c.sequence;
      if (!command_offer_.compare_exchange_strong(offered, 0, std::memory_order_acq_rel)) continue;  // withdrawn
    }
    apply_command(c, timing.cycle);
  }

  a_state_.store(static_cast<std::uint8_t>(sequencer_.state()), std::memory_order_relaxed);
  a_time_s_.store(timing.time_s, std::memory_order_relaxed);
  a_speed_.store(speed_rad_s_, std::memory_order_relaxed);
  a_coasting_.store(sequencer_.coasting(), std::memory_order_relaxed);
  a_cycles_.store(timing.cycle + 1, std::memory_order_release);
  prev_angle_rad_ = angle_rad_;

  // A plant on its own time moves through deadlines the loop missed as well.
  bus_.advance_virtual_time(dt * (1.0 + static_cast<double>(timing.overruns)));
}

RuntimeSnapshot RigLoop::snapshot() const {
  RuntimeSnapshot s;
  s.cycles = a_cycles_.load(std::memory_order_acquire);
  s.state = static_cast<RigState>(a_state_.load(std::memory_order_relaxed));
  s.gain_set_id = a_gain_set_id_.load(std::memory_order_relaxed);
  s.time_s = a_time_s_.load(std::memory_order_relaxed);
  s.overruns = a_overruns_.load(std::memory_order_relaxed);
  s.late_wakeups = a_late_.load(std::memory_order_relaxed);
  s.max_wake_latency_ns = a_max_latency_ns_.load(std::memory_order_relaxed);
  s.dropped_telemetry = telemetry_.dropped();
  s.trips = a_trips_.load(std::memory_order_relaxed);
  s.touchdowns = a_touchdowns_.load(std::memory_order_relaxed);
  s.captures = recorder_.captures();
  s.last_trip_cause = static_cast<TripCause>(a_last_cause_.load(std::memory_order_relaxed));
  s.last_trip_cycle = a_last_trip_cycle_.load(std::memory_order_relaxed);
  s.last_trip_drive = a_last_trip_drive_.load(std::memory_order_relaxed);
  for (std::size_t d = 0; d < bus::kDriveCount; ++d)
    s.drive_error_codes[d] = a_drive_error_codes_[d].load(std::memory_order_relaxed);
  s.coasting = a_coasting_.load(std::memory_order_relaxed);
  s.overruns_trip = overruns_trip_;
  s.speed_rad_s = a_speed_.load(std::memory_order_relaxed);
  for (int i = 0; i < 4; ++i) s.sync.amplitude_m[i] = a_sync_amp_[i].load(std::memory_order_relaxed);
  for (int e = 0; e < 2; ++e) s.sync.radius_m[e] = a_sync_radius_[e].load(std::memory_order_relaxed);
  s.sync.revolutions = a_sync_revs_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace rt::loop
