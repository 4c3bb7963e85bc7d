#include "server/app/runtime_rig_service.hpp"

#include <atomic>
#include <cmath>
#include <iostream>
#include <mutex>
#include <optional>
#include <numbers>
#include <stdexcept>
#include <thread>

#include "db/errors.hpp"
#include "db/store.hpp"
#include "rt/loop/liftup.hpp"
#include "rt/loop/rig_runtime.hpp"
#include "server/app/gainset_service.hpp"
#include "server/app/model_service.hpp"
#include "server/app/app_context.hpp"
#include "server/app/errors.hpp"
#include "server/app/identification_service.hpp"
#include "server/app/loop_config.hpp"
#include "server/stream/stream_hub.hpp"

namespace server::app {

using nlohmann::json;

rt::loop::LoopConfig loop_config_for(const rt::model::MachineParameters& machine) {
  rt::loop::LoopConfig cfg;
  cfg.sample_time_s = machine.sample_time_s;
  cfg.supervisor.clearance_m = machine.backup_clearance_m;
  cfg.supervisor.axial_clearance_m = machine.axial.clearance_m;
  cfg.radial_current_limit_a = machine.drive_current_limit_a;
  cfg.axial_current_limit_a = machine.axial.current_limit_a;
  return cfg;
}

namespace {

json snapshot_json(const rt::loop::RuntimeSnapshot& s) {
  json out = {{"state", rt::control::to_string(s.state)},
              {"active_gainset_id", s.gain_set_id ? json(s.gain_set_id) : json(nullptr)},
              {"time_s", s.time_s},
              {"speed_rpm", s.speed_rad_s * 60.0 / (2 * std::numbers::pi)},
              {"counters", {{"cycles", s.cycles},
                            {"overruns", s.overruns},
                            {"late_wakeups", s.late_wakeups},
                            {"max_wake_latency_ns", s.max_wake_latency_ns},
                            {"dropped_telemetry", s.dropped_telemetry},
                            {"trips", s.trips},
                            {"touchdowns", s.touchdowns},
                            {"captures", s.captures}}},
              {"sync_orbit", {{"amplitude_m", s.sync.amplitude_m},
                              {"radius_m", s.sync.radius_m},
                              {"revolutions", s.sync.revolutions}}}};
  out["last_trip"] = s.trips ? json{{"cause", rt::control::to_string(s.last_trip_cause)}, {"cycle", s.last_trip_cycle}}
                             : json(nullptr);
  return out;
}

}  // namespace

RuntimeRigService::RuntimeRigService(AppContext& ctx, const rt::model::MachineParameters& machine,
                                     std::unique_ptr<RigBus> rig_bus)
    : ctx_(ctx),
      machine_(machine),
      rig_bus_(std::move(rig_bus)),
      runtime_(loop_config_for(machine), rig_bus_->bus()),
      recorder_(ctx),
      pump_(runtime_, *ctx.hub, recorder_, taps_, [this](const rt::loop::Event& e) { handle_event(e); }),
      rotations_(ctx, taps_, machine.sample_time_s, machine.backup_clearance_m, runtime_.config().frame, &recorder_) {
  load_stored_gain_set();
  const bool wall = ctx.config.rig_clock == "wall";
  auto started = runtime_.start({.clock = wall ? rt::loop::ClockKind::wall : rt::loop::ClockKind::virtual_fast,
                                 .telemetry_backpressure = true});
  if (!started.ok) throw std::runtime_error("realtime loop did not start: " + started.error);
  if (!started.warnings.empty()) std::cerr << "bc-server: realtime settings refused:\n" << started.warnings;
  pump_.start();
  IdentificationRig ident;
  ident.runtime = &runtime_;
  ident.machine = machine_;
  ident.latency_cycles = rig_bus_->bus().latency_cycles();
  ident.taps = &taps_;
  ident.recording_run_id = [this] { return recorder_.recording_run_id(); };
  ident.recorder = &recorder_;
  identification_ = std::make_unique<IdentificationService>(ctx_, std::move(ident));
}

RuntimeRigService::~RuntimeRigService() { shutdown(); }

void RuntimeRigService::load_stored_gain_set() {
  std::optional<db::GainSetRecord> gs;
  try {
    gs = ctx_.store->active_gain_set();
  } catch (const std::exception& e) {
    std::cerr << "bc-server: the active gain set could not be read: " << e.what() << "\n";
    return;
  }
  if (!gs) return;
  // The model may have changed since the set was activated (PUT /api/model): the set must still
  // hold the rotor on the model the rig runs now, as POST /api/gainsets/{id}/activate requires.
  std::string why;
  std::optional<std::int64_t> model_id;
  try {
    const auto model = current_model(ctx_);
    model_id = model.record.id;
    const auto verdict = check_gain_set_on_model(*gs, model.parameters);
    if (!gs->stable) {
      why = "its stored stability verdict is unstable";
    } else if (!verdict.stable) {
      why = "unstable on the current model " + std::to_string(model.record.id) + " (closed-loop spectral radius " +
            figure(verdict.spectral_radius) + ")";
    } else {
      const auto check = runtime_.load_initial_gains(radial_gain_set_from_record(*gs), axial_gains_from_record(*gs),
                                                     static_cast<std::uint32_t>(gs->id));
      if (!check.ok) why = std::string("the loop refused it: ") + check.reason;
    }
  } catch (const std::exception& e) {
    why = e.what();
  }
  json details = {{"gain_set_id", gs->id}, {"model_id", model_id ? json(*model_id) : json(nullptr)}};
  if (why.empty()) {
    details["action"] = "loaded_at_start";
    ctx_.log_event("gain_set", "server", details);
    return;
  }
  details["action"] = "not_loaded_at_start";
  details["reason"] = "gain set " + std::to_string(gs->id) + " was active but is not loaded: " + why +
                      "; its active flag is cleared";
  try {
    ctx_.store->clear_active_gain_set("server", details["reason"].get<std::string>());
  } catch (const std::exception& e) {
    details["reason"] = details["reason"].get<std::string>() + " (clearing it failed: " + e.what() + ")";
  }
  std::cerr << "bc-server: " << details["reason"].get<std::string>() << "\n";
  ctx_.log_event("gain_set", "server", details);
}

json RuntimeRigService::state_json() const {
  json out = snapshot_json(runtime_.snapshot());
  out["rig"] = ctx_.config.rig;
  out.update(rig_bus_->describe());
  out["rig_clock"] = ctx_.config.rig_clock;
  out["max_speed_rpm"] = max_speed_rpm();
  const auto rec = recorder_.recording_run_id();
  out["recording_run_id"] = rec ? json(*rec) : json(nullptr);
  out["recorder"] = recorder_.stats_json();
  // Recorded samples are written in the background: a failed write (disk full) shows here.
  const auto w = ctx_.store->writer_stats();
  out["recorder"]["storage_write_failures"] = w.async_failures;
  out["recorder"]["storage_last_error"] = w.async_failures ? json(w.last_async_error) : json(nullptr);
  // A recording that cannot fit the storage budget even after eviction ends here, the run goes on.
  const auto stopped = rec ? ctx_.store->recording_stopped(*rec) : std::nullopt;
  out["recorder"]["recording_stopped"] = stopped ? json(*stopped) : json(nullptr);
  return out;
}

json RuntimeRigService::liftup(const LiftRequest& request, const std::string& actor) {
  std::lock_guard lock(command_mutex_);
  const auto snap = runtime_.snapshot();
  if (snap.state != rt::control::RigState::landed)
    throw WrongState(std::string("lift-up only from landed (rig is ") + rt::control::to_string(snap.state) + ")");
  rt::loop::Command c;
  c.type = rt::loop::CommandType::lift;
  c.profile = request.profile == "ramp" ? rt::control::LiftProfile::ramp : rt::control::LiftProfile::step;
  c.ramp_time_s = request.ramp_s;
  std::int64_t gain_set_id = snap.gain_set_id;
  std::optional<std::int64_t> model_id;
  const bool switching = request.gain_set_id && *request.gain_set_id != snap.gain_set_id;
  if (switching) {
    const auto gs = ctx_.store->get_gain_set(*request.gain_set_id);
    const auto verdict = check_gain_set_on_model(gs, current_model(ctx_).parameters);
    if (!gs.stable || !verdict.stable)
      throw FieldError("gainset_id", std::to_string(gs.id), "names a gain set that is not stable on the current model");
    // The loop loads it only if it lifts: a refused lift-up leaves the loaded gains as they were.
    c.with_gains = true;
    c.radial = radial_gain_set_from_record(gs);
    c.axial = axial_gains_from_record(gs);
    c.has_axial = true;
    c.gain_set_id = static_cast<std::uint32_t>(gs.id);
    gain_set_id = gs.id;
    model_id = gs.model_id;
  }
  if (gain_set_id == 0) throw WrongState("no gain set loaded: activate one or pass gainset_id");
  if (!model_id) model_id = ctx_.store->get_gain_set(gain_set_id).model_id;  // the gain set's design model
  db::RunStart start;
  start.kind = "liftup";
  start.gain_set_id = gain_set_id;
  start.model_id = model_id;
  start.config = {{"rig", ctx_.config.rig}, {"profile", request.profile}, {"ramp_s", request.ramp_s}, {"actor", actor}};
  start.software_version = kSoftwareVersion;
  // The recorder holds what the pump drains from here on, so the run can start at the command's
  // cycle whenever the answer comes; the loop's answer comes before anything is stored.
  recorder_.arm(snap.cycles);
  const auto r = runtime_.send(c);
  if (!r.accepted) {
    recorder_.disarm();
    throw_not_accepted(r, "lift-up");
  }
  json out = {{"accepted", true}, {"cycle", r.cycle}, {"gainset_id", gain_set_id}, {"run_id", nullptr}};
  // The rotor is lifting: what follows records it and cannot undo it, so a storage failure is
  // reported in the answer, not as a refusal.
  if (switching) {
    try {
      ctx_.store->activate_gain_set(gain_set_id, actor);
    } catch (const std::exception& e) {
      out["storage_error"] = std::string("gain set ") + std::to_string(gain_set_id) + " is loaded but its activation is not stored: " + e.what();
    }
  }
  std::optional<std::int64_t> run_id;
  try {
    run_id = recorder_.begin(start, r.cycle);
    out["run_id"] = *run_id;
  } catch (const std::exception& e) {
    out["recording_error"] = std::string("the lift-up is not recorded: ") + e.what();
  }
  ctx_.log_event("command", actor, {{"command", "lift"}, {"gain_set_id", gain_set_id}, {"cycle", r.cycle}}, run_id);
  return out;
}

json RuntimeRigService::land(const std::string& actor) { return simple(rt::loop::CommandType::land, actor, {}); }

json RuntimeRigService::reset(const std::string& actor) { return simple(rt::loop::CommandType::reset, actor, {}); }

json RuntimeRigService::trip(const std::string& reason, const std::string& actor) {
  // Not under command_mutex_ and not through the command ring: a trip waits for nothing.
  const auto r = runtime_.trip(kTripConfirmTimeout);
  ctx_.log_event("trip", actor, {{"cause", "commanded"}, {"reason", reason}, {"accepted", r.accepted}, {"cycle", r.cycle}});
  if (!r.accepted) throw_not_accepted(r, "trip");
  return {{"accepted", true}, {"cycle", r.cycle}, {"acknowledged_monotonic_ns", r.answered_monotonic_ns}};
}

json RuntimeRigService::rotate(const RotationRequest& request, const std::string& actor) {
  // Checked before the command: a refused request changes nothing.
  RotationRuns::check(request, max_speed_rpm());
  if (request.speed_rpm == 0.0) {
    json out = simple(rt::loop::CommandType::stop_rotation, actor, {{"speed_rpm", 0}});
    rotations_.end("rotation stopped");
    out["run_id"] = nullptr;
    out["revolutions"] = nullptr;
    return out;
  }
  rt::loop::Command c;
  c.type = rt::loop::CommandType::rotate;
  c.speed_rad_s = request.speed_rpm * 2 * std::numbers::pi / 60.0;
  json out = send_logged(c, actor, {{"command", "rotate"}, {"speed_rpm", request.speed_rpm}, {"revolutions", request.revolutions}});
  const auto snap = runtime_.snapshot();
  RotationRuns::Context context;
  context.actor = actor;
  context.rig = ctx_.config.rig;
  context.gain_set_id = snap.gain_set_id;
  context.parent_run_id = recorder_.recording_run_id();
  context.from_cycle = snap.cycles;
  out["revolutions"] = request.revolutions;
  // The rotor turns: the run only records it, so a storage failure (a full disk) is reported in
  // the answer, as for a lift-up, not as a refusal of a command the loop applied.
  try {
    out["run_id"] = rotations_.begin(request, context);
  } catch (const std::exception& e) {
    out["run_id"] = nullptr;
    out["recording_error"] = std::string("the rotation is not recorded: ") + e.what();
  }
  return out;
}

double RuntimeRigService::max_speed_rpm() const { return ctx_.config.max_speed_rpm; }

void RuntimeRigService::activate_gain_set(const db::GainSetRecord& gs, const std::string& actor) {
  std::lock_guard lock(command_mutex_);
  const auto state = runtime_.snapshot().state;
  if (state == rt::control::RigState::lifting || state == rt::control::RigState::landing ||
      state == rt::control::RigState::identifying)
    throw WrongState(std::string("gain sets are not switched while ") + rt::control::to_string(state));
  // Also in the identification's orbit window, before the rig is identifying: the run is stored
  // with the gain set it started on.
  if (identification_->running()) throw Busy("gain sets are not switched while an identification runs");
  load_gains_locked(gs);
  ctx_.log_event("command", actor, {{"command", "load_gains"}, {"gain_set_id", gs.id}});
}

void RuntimeRigService::shutdown() {
  if (shut_down_.exchange(true)) return;
  identification_->stop();  // ends the excitation cleanly before landing
  rotations_.end("server shutdown");
  // Land if levitated; trip if landing does not finish in time.
  using rt::control::RigState;
  auto state = runtime_.snapshot().state;
  if (state == RigState::rotating) {
    rt::loop::Command c;
    c.type = rt::loop::CommandType::stop_rotation;
    runtime_.send(c);
    wait_for({RigState::levitating}, std::chrono::seconds(5));
    state = runtime_.snapshot().state;
  }
  if (state == RigState::identifying) {
    rt::loop::Command c;
    c.type = rt::loop::CommandType::identify_end;
    runtime_.send(c);
    state = runtime_.snapshot().state;
  }
  if (state == RigState::lifting || state == RigState::levitating) {
    rt::loop::Command c;
    c.type = rt::loop::CommandType::land;
    runtime_.send(c);
    if (!wait_for({RigState::landed}, std::chrono::seconds(5))) {
      runtime_.trip();
      std::cerr << "bc-server: landing did not finish at shutdown; tripped\n";
    }
  } else if (state != RigState::landed && state != RigState::tripped) {
    runtime_.trip();
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // let the pump take the last samples
  pump_.stop();
  recorder_.finish_all(runtime_.snapshot().state == RigState::landed ? "completed" : "aborted", "server shutdown");
  runtime_.stop();
}

json RuntimeRigService::simple(rt::loop::CommandType type, const std::string& actor, json details) {
  rt::loop::Command c;
  c.type = type;
  details["command"] = rt::loop::to_string(type);
  return send_logged(c, actor, details);
}

json RuntimeRigService::send_logged(rt::loop::Command c, const std::string& actor, const json& details) {
  std::lock_guard lock(command_mutex_);
  const auto r = runtime_.send(c);
  if (!r.accepted) throw_not_accepted(r, rt::loop::to_string(c.type));
  json d = details;
  d["cycle"] = r.cycle;
  ctx_.log_event("command", actor, d, recorder_.recording_run_id());
  return {{"accepted", true}, {"cycle", r.cycle}};
}

void RuntimeRigService::load_gains_locked(const db::GainSetRecord& gs) {
  rt::loop::Command c;
  c.type = rt::loop::CommandType::load_gains;
  c.radial = radial_gain_set_from_record(gs);
  c.axial = axial_gains_from_record(gs);
  c.has_axial = true;
  c.gain_set_id = static_cast<std::uint32_t>(gs.id);
  const auto r = runtime_.send(c);
  if (!r.accepted) throw_not_accepted(r, "loading gain set " + std::to_string(gs.id));
}

bool RuntimeRigService::wait_for(std::initializer_list<rt::control::RigState> states, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto s = runtime_.snapshot().state;
    for (auto want : states)
      if (s == want) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

void RuntimeRigService::handle_event(const rt::loop::Event& e) {
  json details = {{"event", rt::loop::to_string(e.kind)},
                  {"state", rt::control::to_string(e.state)},
                  {"previous", rt::control::to_string(e.previous)},
                  {"cycle", e.cycle},
                  {"loop_time_s", e.time_s}};
  std::string kind = "state_change";
  if (e.kind == rt::loop::EventKind::trip) {
    kind = "trip";
    details["cause"] = rt::control::to_string(e.cause);
  } else if (e.kind == rt::loop::EventKind::touchdown) {
    kind = "touchdown";
  } else if (e.kind == rt::loop::EventKind::gains_switched) {
    kind = "gain_set";
    details["gain_set_id"] = e.gain_set_id;
  } else if (e.kind == rt::loop::EventKind::capture_frozen) {
    return;  // stored with the capture
  }
  ctx_.log_event(kind, "loop", details, recorder_.run_at(e.cycle));
  if (e.kind == rt::loop::EventKind::state_changed || e.kind == rt::loop::EventKind::trip) {
    json state = state_json();
    state["op"] = "state";
    ctx_.hub->broadcast(state);
  }
  recorder_.on_event(e);  // ends or marks the lift-up run the event falls in
}

void RuntimeRigService::throw_not_accepted(const rt::loop::SendResult& r, const std::string& command) const {
  using rt::loop::SendOutcome;
  const std::string state = rt::control::to_string(runtime_.snapshot().state);
  switch (r.outcome) {
    case SendOutcome::refused: throw WrongState(command + " refused: " + r.reason);
    case SendOutcome::not_taken:
      // A trip is never withdrawn (RigRuntime::trip): it is pending, not lost.
      throw NotTaken(command + (command == "trip" ? " not confirmed: " : " not applied: ") + r.reason + " (rig " + state + ")",
                     state);
    case SendOutcome::accepted:
    case SendOutcome::not_running: break;
  }
  throw Unavailable(command + " not applied: " + r.reason + " (rig " + state + ")");
}

std::unique_ptr<RigService> RigService::create(AppContext& ctx) {
  return std::make_unique<RuntimeRigService>(ctx, current_model(ctx).parameters, make_rig_bus(ctx));
}

}  // namespace server::app
