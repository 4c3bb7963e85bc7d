#include "rt/loop/rig_runtime.hpp"

#include <memory>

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
  while (!stop_requested_.load(std::memory_order_relaxed)) {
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

SendResult RigRuntime::send(Command command, std::chrono::milliseconds timeout) {
  SendResult out;
  std::lock_guard<std::mutex> lock(send_mutex_);
  if (!running()) {
    out.reason = "loop not running";
    return out;
  }
  command.sequence = next_sequence_++;
  if (!loop_.commands().try_push(command)) {
    out.reason = "command queue full";
    return out;
  }
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  CommandResult r;
  while (std::chrono::steady_clock::now() < deadline) {
    while (loop_.results().try_pop(r)) {
      if (r.sequence == command.sequence) {
        out.accepted = r.accepted;
        out.reason = r.reason ? r.reason : "";
        out.cycle = r.cycle;
        return out;
      }
    }
    if (!running()) break;
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  out.reason = "no reply from the loop within the timeout (the command may still be applied)";
  return out;
}

}  // namespace rt::loop
