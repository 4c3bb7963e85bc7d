#include "server/app/runtime_rig_service.hpp"

#include <atomic>
#include <cmath>
#include <iostream>
#include <mutex>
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
      rotations_(ctx, taps_, machine.sample_time_s, machine.backup_clearance_m, runtime_.config().frame) {
  const bool wall = ctx.config.rig_clock == "wall";
  auto started = runtime_.start({.clock = wall ? rt::loop::ClockKind::wall : rt::loop::ClockKind::virtual_fast});
  if (!started.ok) throw std::runtime_error("realtime loop did not start: " + started.error);
  if (!started.warnings.empty()) std::cerr << "bc-server: realtime settings refused:\n" << started.warnings;
  pump_.start();
  IdentificationRig ident;
  ident.runtime = &runtime_;
  ident.machine = machine_;
  ident.latency_cycles = rig_bus_->bus().latency_cycles();
  ident.taps = &taps_;
  ident.recording_run_id = [this] { return recorder_.recording_run_id(); };
  identification_ = std::make_unique<IdentificationService>(ctx_, std::move(ident));
}

RuntimeRigService::~RuntimeRigService() { shutdown(); }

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
  std::int64_t gain_set_id = snap.gain_set_id;
  if (request.gain_set_id && *request.gain_set_id != snap.gain_set_id) {
    const auto gs = ctx_.store->get_gain_set(*request.gain_set_id);
    const auto verdict = check_gain_set_on_model(gs, current_model(ctx_).parameters);
    if (!verdict.stable)
      throw FieldError("gainset_id", std::to_string(gs.id), "names a gain set that is not stable on the current model");
    load_gains_locked(gs);
    ctx_.store->activate_gain_set(gs.id, actor);
    gain_set_id = gs.id;
  }
  if (gain_set_id == 0) throw WrongState("no gain set loaded: activate one or pass gainset_id");
  db::RunStart start;
  start.kind = "liftup";
  start.gain_set_id = gain_set_id;
  start.model_id = ctx_.store->get_gain_set(gain_set_id).model_id;  // the gain set's design model
  start.config = {{"rig", ctx_.config.rig}, {"profile", request.profile}, {"ramp_s", request.ramp_s}, {"actor", actor}};
  start.software_version = kSoftwareVersion;
  // Events the pump has not handled yet (the landing of a reset, say) happened before this cycle
  // and must not close the recording begun here.
  recording_since_cycle_ = snap.cycles;
  const auto run_id = recorder_.begin(start);
  rt::loop::Command c;
  c.type = rt::loop::CommandType::lift;
  c.profile = request.profile == "ramp" ? rt::control::LiftProfile::ramp : rt::control::LiftProfile::step;
  c.ramp_time_s = request.ramp_s;
  const auto r = runtime_.send(c);
  if (!r.accepted) {
    recorder_.finish("failed", "lift refused: " + r.reason);
    throw WrongState("lift-up refused: " + r.reason);
  }
  ctx_.log_event("command", actor, {{"command", "lift"}, {"gain_set_id", gain_set_id}, {"cycle", r.cycle}}, run_id);
  return {{"accepted", true}, {"run_id", run_id}, {"cycle", r.cycle}, {"gainset_id", gain_set_id}};
}

json RuntimeRigService::land(const std::string& actor) { return simple(rt::loop::CommandType::land, actor, {}); }

json RuntimeRigService::reset(const std::string& actor) { return simple(rt::loop::CommandType::reset, actor, {}); }

json RuntimeRigService::trip(const std::string& reason, const std::string& actor) {
  rt::loop::Command c;
  c.type = rt::loop::CommandType::trip;
  const auto r = runtime_.send(c);
  ctx_.log_event("trip", actor, {{"cause", "commanded"}, {"reason", reason}, {"accepted", r.accepted}});
  if (!r.accepted) throw Unavailable("trip did not reach the loop: " + r.reason);
  return {{"accepted", true}, {"cycle", r.cycle}};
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
  out["run_id"] = rotations_.begin(request, context);
  out["revolutions"] = request.revolutions;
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
      rt::loop::Command t;
      t.type = rt::loop::CommandType::trip;
      runtime_.send(t);
      std::cerr << "bc-server: landing did not finish at shutdown; tripped\n";
    }
  } else if (state != RigState::landed && state != RigState::tripped) {
    rt::loop::Command t;
    t.type = rt::loop::CommandType::trip;
    runtime_.send(t);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // let the pump take the last samples
  pump_.stop();
  recorder_.finish(runtime_.snapshot().state == RigState::landed ? "completed" : "aborted", "server shutdown");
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
  if (!r.accepted) throw WrongState(std::string(rt::loop::to_string(c.type)) + " refused: " + r.reason);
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
  if (!r.accepted) throw WrongState("loading gain set " + std::to_string(gs.id) + " refused: " + r.reason);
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
  ctx_.log_event(kind, "loop", details, recorder_.recording_run_id());
  if (e.kind == rt::loop::EventKind::state_changed || e.kind == rt::loop::EventKind::trip) {
    json state = state_json();
    state["op"] = "state";
    ctx_.hub->broadcast(state);
  }
  // Close the recording when the rotor is down again (after the lift-up that began it).
  if (e.cycle <= recording_since_cycle_) return;
  if (e.kind == rt::loop::EventKind::trip) {
    recorder_.finish("failed", std::string("trip: ") + rt::control::to_string(e.cause));
  } else if (e.kind == rt::loop::EventKind::state_changed && e.state == rt::control::RigState::landed) {
    recorder_.finish("completed", "");
  } else if (e.kind == rt::loop::EventKind::state_changed && e.state == rt::control::RigState::levitating &&
             e.previous == rt::control::RigState::lifting) {
    recorder_.mark_levitating(e.time_s);
  }
}

std::unique_ptr<RigService> RigService::create(AppContext& ctx) {
  return std::make_unique<RuntimeRigService>(ctx, current_model(ctx).parameters, make_rig_bus(ctx));
}

}  // namespace server::app
