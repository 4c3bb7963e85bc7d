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

void RigLoop::push_event(EventKind kind, RigState previous, TripCause cause) {
  Event e;
  e.kind = kind;
  e.cycle = sample_.cycle;
  e.time_s = sample_.time_s;
  e.state = sequencer_.state();
  e.previous = previous;
  e.cause = cause;
  e.gain_set_id = a_gain_set_id_.load(std::memory_order_relaxed);
  events_.try_push(e);
}

void RigLoop::trip(TripCause cause, std::uint64_t cycle) {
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
  push_event(EventKind::trip, previous, cause);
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
      if (!why && c.with_gains) why = load_gains(c, before);
      if (!why && !radial_.loaded()) why = "no radial gain set loaded";
      if (!why && !axial_loaded_) why = "no axial gains loaded";
      if (!why) why = sequencer_.request_lift(c.profile, c.ramp_time_s, y_m_);
      break;
    case CommandType::land: why = sequencer_.request_land(); break;
    case CommandType::trip:
      trip(TripCause::commanded, cycle);
      break;
    case CommandType::rotate: why = sequencer_.request_rotate(c.speed_rad_s); break;
    case CommandType::stop_rotation: why = sequencer_.request_stop_rotation(); break;
    case CommandType::identify_begin: why = sequencer_.request_identify_begin(); break;
    case CommandType::identify_end: why = sequencer_.request_identify_end(); break;
    case CommandType::reset:
      why = sequencer_.request_reset();
      if (!why) {
        supervisor_.reset_counters();
        fault_reset_cycles_ = 3;
      }
      break;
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

  // 1. read (and write last cycle's outputs)
  bus_status_ = bus_.exchange(outputs_, inputs_);
  if (bus_status_ != bus::BusStatus::ok) flags |= telemetry::flag::bus_error;
  decode_inputs();
  sample_.cycle = timing.cycle;
  sample_.time_s = timing.time_s;

  // backup-bearing contact with hysteresis; a rising edge is a touchdown
  double max_radius = 0.0;
  for (int e = 0; e < 2; ++e) max_radius = std::max(max_radius, magnitude(y_m_(2 * e), y_m_(2 * e + 1)));
  const double clearance = config_.supervisor.clearance_m;
  bool touchdown = false;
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
    const bool on = control::currents_enabled(state);
    in.drive_enabled = {on, on, on, state == RigState::rotating, false};
    for (std::size_t d = 0; d < bus::kDriveCount; ++d) {
      in.statusword[d] = inputs_.drives[d].statusword;
      in.error_code[d] = inputs_.drives[d].error_code;
    }
    in.sensor_status = inputs_.sensors.status;
    in.overrun = timing.overruns > 0;
    in.missed_deadlines = timing.overruns;
    in.all_finite = y_m_.allFinite() && std::isfinite(z_m_) && radial_.finite() && axial_.finite() &&
                    std::isfinite(speed_rad_s_);
    in.speed_rad_s = speed_rad_s_;
    const TripCause cause = supervisor_.check(in);
    if (cause != TripCause::none) {
      trip(cause, timing.cycle);
      tripped_now = true;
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

  // 4. control
  const bool want_on = control::currents_enabled(state);
  const bool drives_ready = drive_enabled(kAxial) && drive_enabled(kLevD) && drive_enabled(kLevNd);
  control::RadialVector u = control::RadialVector::Zero();
  double axial_a = 0.0;
  if (want_on && drives_ready) {
    if (!controllers_running_) {
      radial_.initialise_from_measurement(y_m_);
      axial_.reset();
      sent_u_.setZero();
      controllers_running_ = true;
    }
    u = radial_.update(y_m_, sequencer_.reference(), sent_u_);
    axial_a = axial_.update(z_m_, config_.axial_reference_m);
    if (radial_.saturated()) flags |= telemetry::flag::saturated;
  } else {
    controllers_running_ = false;
  }

  // speed loop of the D-end torque drive
  const bool torque_on = state == RigState::rotating;
  if (torque_on) {
    const double target = sequencer_.speed_reference();
    const double step = config_.speed_accel_rad_s2 * dt;
    speed_ref_ramped_rad_s_ += std::clamp(target - speed_ref_ramped_rad_s_, -step, step);
    const double e = speed_ref_ramped_rad_s_ - speed_rad_s_;
    const double raw = config_.speed_kp_a_per_rad_s * e + config_.speed_ki_a_per_rad * speed_integral_a_;
    torque_q_a_ = std::clamp(raw, -config_.torque_current_limit_a, config_.torque_current_limit_a);
    if (torque_q_a_ == raw || (raw > torque_q_a_) != (e > 0.0)) speed_integral_a_ += e * dt;
  } else {
    speed_ref_ramped_rad_s_ = 0.0;
    speed_integral_a_ = 0.0;
    torque_q_a_ = 0.0;
  }
  update_sync(angle_rad_);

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
  const bool on_now = control::currents_enabled(state);
  if (fault_reset_cycles_ > 0) --fault_reset_cycles_;
  outputs_.drives[kAxial] = {controlword_for(kAxial, on_now), bus::amps_to_milliamps(on_now ? axial_a : 0.0), 0};
  outputs_.drives[kLevD] = {controlword_for(kLevD, on_now), bus::amps_to_milliamps(on_now ? ref_dq[0].d : 0.0),
                            bus::amps_to_milliamps(on_now ? ref_dq[0].q : 0.0)};
  outputs_.drives[kLevNd] = {controlword_for(kLevNd, on_now), bus::amps_to_milliamps(on_now ? ref_dq[1].d : 0.0),
                             bus::amps_to_milliamps(on_now ? ref_dq[1].q : 0.0)};
  outputs_.drives[kTorqueD] = {controlword_for(kTorqueD, torque_on && on_now), 0,
                               bus::amps_to_milliamps(torque_on && on_now ? torque_q_a_ : 0.0)};
  outputs_.drives[idx(DriveIndex::torque_nd)] = {controlword_for(idx(DriveIndex::torque_nd), false), 0, 0};
  sent_u_ = on_now ? u : control::RadialVector::Zero();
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
  a_cycles_.store(timing.cycle + 1, std::memory_order_release);
  prev_angle_rad_ = angle_rad_;

  bus_.advance_virtual_time(dt);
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
  s.speed_rad_s = a_speed_.load(std::memory_order_relaxed);
  for (int i = 0; i < 4; ++i) s.sync.amplitude_m[i] = a_sync_amp_[i].load(std::memory_order_relaxed);
  for (int e = 0; e < 2; ++e) s.sync.radius_m[e] = a_sync_radius_[e].load(std::memory_order_relaxed);
  s.sync.revolutions = a_sync_revs_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace rt::loop
