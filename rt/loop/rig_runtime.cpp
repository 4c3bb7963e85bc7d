#include "rt/loop/rig_runtime.hpp"

#include <chrono>
#include <memory>
#include <string>
#include <thread>

namespace rt::loop {

const char* to_string(WallPacing pacing) {
  switch (pacing) {
    case WallPacing::by_plant_time: return "by_plant_time";
    case WallPacing::deadlines: return "deadlines";
    case WallPacing::batched: return "batched";
  }
  return "unknown";
}

WallPacing resolve_pacing(WallPacing requested, bus::PlantTime plant) {
  if (requested != WallPacing::by_plant_time) return requested;
  return plant == bus::PlantTime::per_exchange ? WallPacing::batched : WallPacing::deadlines;
}

RigRuntime::RigRuntime(const LoopConfig& config, bus::Bus& bus) : loop_(config, bus) {}

RigRuntime::~RigRuntime() { stop(); }

control::GainCheck RigRuntime::load_initial_gains(const control::RadialGainSet& radial,
                                                  const control::AxialPidGains& axial, std::uint32_t gain_set_id) {
  if (running()) return {false, "loop running: send a load_gains command"};
  return loop_.load_initial_gains(radial, axial, gain_set_id);
}

StartResult RigRuntime::start(const StartOptions& options) {
  StartResult result;
  if (running() || thread_.joinable()) {
    result.error = "already running";
    return result;
  }
  stop_requested_.store(false);
  std::atomic<int> ready{0};
  thread_ = std::thread([this, options, &ready] { run(options, &ready); });
  while (ready.load(std::memory_order_acquire) == 0) std::this_thread::sleep_for(std::chrono::microseconds(100));
  result = last_start_;
  return result;
}

void RigRuntime::run(StartOptions options, std::atomic<int>* ready) {
  StartResult r;
  std::unique_ptr<CycleClock> clock;
  const double period_s = loop_.config().sample_time_s;
  if (options.clock == ClockKind::wall) {
    r.realtime = apply_realtime_settings(options.realtime);
    r.warnings = r.realtime.warnings;
    r.pacing = resolve_pacing(options.pacing, loop_.plant_time());
    const auto period_ns = static_cast<std::int64_t>(period_s * 1e9 + 0.5);
    if (r.pacing == WallPacing::batched)
      clock = std::make_unique<PacedClock>(period_ns, options.batch_cycles, options.max_lag_ns);
    else
      clock = std::make_unique<WallClock>(period_ns, options.spin_ns, options.late_ns);
  } else {
    clock = std::make_unique<VirtualClock>(period_s);
  }
  r.ok = true;
  last_start_ = r;
  running_.store(true, std::memory_order_release);
  ready->store(1, std::memory_order_release);  // `ready` is dead after this point
  clock->start();
  std::uint64_t n = 0;
  const bool backpressure = options.telemetry_backpressure && options.clock == ClockKind::virtual_fast;
  auto& ring = loop_.telemetry();
  while (!stop_requested_.load(std::memory_order_relaxed)) {
    // Virtual time: waiting costs nothing physical (the twin waits with the loop).
    while (backpressure && ring.size() > ring.capacity() / 2 && !stop_requested_.load(std::memory_order_relaxed) &&
           !loop_.trip_pending())
      std::this_thread::sleep_for(std::chrono::microseconds(50));
    const CycleTiming t = clock->wait_next();
    loop_.cycle(t);
    if (options.max_cycles != 0 && ++n >= options.max_cycles) break;
  }
  running_.store(false, std::memory_order_release);
}

void RigRuntime::stop() {
  stop_requested_.store(true);
  if (thread_.joinable()) thread_.join();
  running_.store(false);
}

const char* to_string(SendOutcome outcome) {
  switch (outcome) {
    case SendOutcome::accepted: return "accepted";
    case SendOutcome::refused: return "refused";
    case SendOutcome::not_taken: return "not_taken";
    case SendOutcome::not_running: return "not_running";
  }
  return "?";
}

SendResult RigRuntime::send(Command command, std::chrono::milliseconds take_timeout) {
  if (command.type == CommandType::trip) return trip(take_timeout);
  SendResult out;
  std::lock_guard<std::mutex> lock(send_mutex_);
  if (!running()) {
    out.reason = "loop not running";
    return out;
  }
  command.sequence = next_sequence_++;
  command.withdrawable = true;
  loop_.command_offer().store(command.sequence, std::memory_order_release);
  if (!loop_.commands().try_push(command)) {
    loop_.command_offer().store(0, std::memory_order_release);
    out.reason = "command queue full";
    return out;
  }
  const auto deadline = std::chrono::steady_clock::now() + take_timeout;
  bool withdraw_tried = false;
  CommandResult r;
  for (;;) {
    while (loop_.results().try_pop(r)) {
      if (r.sequence != command.sequence) continue;  // a direct user's result (tests): not ours
      out.accepted = r.accepted;
      out.outcome = r.accepted ? SendOutcome::accepted : SendOutcome::refused;
      out.reason = r.reason ? r.reason : "";
      out.cycle = r.cycle;
      out.answered_monotonic_ns = monotonic_ns();
      return out;
    }
    if (!withdraw_tried && (std::chrono::steady_clock::now() >= deadline || !running())) {
      withdraw_tried = true;
      std::uint64_t offered = command.sequence;
      if (loop_.command_offer().compare_exchange_strong(offered, 0, std::memory_order_acq_rel)) {
        out.outcome = running() ? SendOutcome::not_taken : SendOutcome::not_running;
        out.reason = running() ? "the loop did not take the command within " + std::to_string(take_timeout.count()) +
                                     " ms; withdrawn, not applied"
                               : "loop stopped before taking the command; not applied";
        return out;
      }
      // The loop has claimed it: it is being applied and its verdict follows in the same cycle.
    }
    if (withdraw_tried && !running()) {
      // Claimed, then the loop stopped before publishing (stop() inside that cycle): applied or not,
      // the verdict is lost with the loop.
      out.outcome = SendOutcome::not_running;
      out.reason = "loop stopped while applying the command";
      return out;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
}

SendResult RigRuntime::trip(std::chrono::milliseconds timeout) {
  SendResult out;
  if (!running()) {
    out.reason = "loop not running";
    return out;
  }
  const std::uint64_t request = loop_.request_trip();
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (loop_.trips_applied() < request) {
    if (std::chrono::steady_clock::now() >= deadline || !running()) {
      out.outcome = running() ? SendOutcome::not_taken : SendOutcome::not_running;
      out.reason = running() ? "the loop has not run a cycle within " + std::to_string(timeout.count()) +
                                   " ms; the trip stays requested and applies at its next cycle"
                             : "loop stopped";
      return out;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(20));
  }
  out.accepted = true;
  out.outcome = SendOutcome::accepted;
  out.cycle = loop_.trip_applied_cycle();
  out.answered_monotonic_ns = monotonic_ns();
  return out;
}

}  // namespace rt::loop
