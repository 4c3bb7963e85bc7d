#pragma once
/// @file
/// The thread-owning facade the server uses: one realtime thread runs `RigLoop::cycle` on a chosen
/// clock; everything else talks to it through bounded lock-free rings and atomics.
///
/// Usage (server side):
///   RigRuntime rt(loop_config, bus);                 // bus: SimBus (twin), DesignModelBus, EthercatBus
///   rt.load_initial_gains(radial, axial, id);         // before start, or later via load_gains
///   auto started = rt.start({ClockKind::wall, realtime_options});   // warnings in started.warnings
///   auto r = rt.send(Command{.type = CommandType::lift});           // accepted / refused with reason
///   rt.telemetry().try_pop(sample) ...                // ONE consumer thread drains and fans out
///   rt.snapshot()                                     // any thread, any time
///   rt.collect_capture(samples, info)                 // frozen pre-trigger captures (touchdowns, trips)
///   rt.poll_event(event)                              // state changes, trips, touchdowns, gain switches
///   rt.stop();
///
/// `send` may be called from several threads (it serialises senders with a mutex, off the loop thread),
/// pushes the command into the SPSC command ring and waits for the loop's verdict, which is applied at
/// the next cycle boundary. A command the loop has not taken within the wait bound is withdrawn
/// (`SendOutcome::not_taken`: guaranteed never applied); one it has taken is always answered with
/// the loop's real verdict. `trip` bypasses both the mutex and the ring (RigLoop::request_trip).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "rt/loop/rig_loop.hpp"

namespace rt::loop {

enum class ClockKind : std::uint8_t {
  wall = 0,          ///< 50 µs absolute deadlines, realtime settings applied
  virtual_fast = 1,  ///< virtual time, as fast as the CPU allows
};

/// How the wall clock paces the loop (ClockKind::wall only).
enum class WallPacing : std::uint8_t {
  /// `deadlines` for a plant on its own time (hardware: every deadline matters), `batched` for a
  /// plant that advances one cycle per exchange (the twin: a late cycle changes nothing physical).
  by_plant_time = 0,
  deadlines = 1,  ///< WallClock: sleep to each 50 µs deadline, then spin to it (`spin_ns`)
  batched = 2,    ///< PacedClock: sleep only when ahead, run `batch_cycles` cycles per wake-up
};
const char* to_string(WallPacing pacing);
/// `by_plant_time` resolved for `plant`; other choices are returned as they are.
WallPacing resolve_pacing(WallPacing requested, bus::PlantTime plant);

struct StartOptions {
  ClockKind clock = ClockKind::wall;
  RealtimeOptions realtime{};
  WallPacing pacing = WallPacing::by_plant_time;
  std::int64_t spin_ns = 5'000;    ///< deadlines: spin before each deadline
  std::int64_t late_ns = 20'000;   ///< deadlines: late wake-up threshold
  std::uint32_t batch_cycles = 20; ///< batched: cycles per wake-up (1 ms at 50 µs)
  std::int64_t max_lag_ns = 100'000'000;  ///< batched: a lag beyond this is given up, not caught up
  std::uint64_t max_cycles = 0;    ///< stop after this many cycles (0 = until stop())
  /// virtual_fast only: before each cycle, wait (50 µs sleeps) while the telemetry ring is more
  /// than half full, so a consumer that falls behind pauses the virtual experiment instead of
  /// losing its samples (on a busy 2-core machine the unpaced twin outruns the server's telemetry
  /// consumer and the ring drops tens of thousands of samples). A requested trip and stop() never
  /// wait. Off by default: a user that drains nothing would stall the loop.
  bool telemetry_backpressure = false;
};

struct StartResult {
  bool ok = false;
  std::string error;               ///< why it did not start
  std::string warnings;            ///< realtime settings that were refused
  RealtimeReport realtime{};
  WallPacing pacing = WallPacing::by_plant_time;  ///< what the wall clock resolved to (deadlines | batched)
};

enum class SendOutcome : std::uint8_t {
  accepted = 0,      ///< the loop applied it
  refused = 1,       ///< the loop refused it (reason: the loop's)
  not_taken = 2,     ///< the loop did not take it within the wait bound; withdrawn, never applied
  not_running = 3,   ///< no loop is running, or the command ring is full; nothing sent
};
const char* to_string(SendOutcome outcome);

struct SendResult {
  bool accepted = false;
  SendOutcome outcome = SendOutcome::not_running;
  std::string reason;              ///< why not accepted ("loop not running", "command queue full", the loop's reason, ...)
  std::uint64_t cycle = 0;         ///< cycle at whose end the loop applied (or refused) it
  /// monotonic_ns() (CLOCK_MONOTONIC) when this side saw the loop's verdict: with the sender's own
  /// clock reading before the call, how long the command took to reach the loop.
  std::int64_t answered_monotonic_ns = 0;
};

class RigRuntime {
 public:
  RigRuntime(const LoopConfig& config, bus::Bus& bus);
  ~RigRuntime();
  RigRuntime(const RigRuntime&) = delete;
  RigRuntime& operator=(const RigRuntime&) = delete;

  /// Before start only (refused while running).
  control::GainCheck load_initial_gains(const control::RadialGainSet& radial, const control::AxialPidGains& axial,
                                        std::uint32_t gain_set_id);
  void set_excitation(ExcitationHook* hook) { loop_.set_excitation(hook); }

  StartResult start(const StartOptions& options);
  /// Stops the loop thread (the rig keeps its last outputs; trip first to land it safely).
  void stop();
  bool running() const { return running_.load(std::memory_order_acquire); }

  /// Sends one command and waits for the loop's verdict: up to `take_timeout` for the loop to take it
  /// (else it is withdrawn: not_taken), then for as long as the loop, which has taken it, needs to
  /// answer. A trip goes through `trip`.
  SendResult send(Command command, std::chrono::milliseconds take_timeout = kDefaultTakeTimeout);
  /// Commanded trip at the next cycle boundary, ahead of any queued command and without waiting for
  /// another sender. Waits up to `timeout` for the loop to confirm; if it does not (the loop is not
  /// running cycles), the outcome is not_taken but the request stays: the loop trips at its next cycle.
  SendResult trip(std::chrono::milliseconds timeout = kDefaultTakeTimeout);

  /// How long a command may wait for the loop to take it: long enough for any scheduling stall of
  /// a loaded desktop (the loop takes a command within one cycle when it runs), short enough for an
  /// operator to get an answer while the loop is truly stopped.
  static constexpr std::chrono::milliseconds kDefaultTakeTimeout{5000};

  /// Telemetry consumer end (exactly one consumer thread).
  telemetry::SpscRing<telemetry::Sample>& telemetry() { return loop_.telemetry(); }
  /// Events (one consumer thread). Returns false when none.
  bool poll_event(Event& event) { return loop_.events().try_pop(event); }
  /// Oldest frozen pre-trigger capture, if any.
  bool collect_capture(std::vector<telemetry::Sample>& samples, telemetry::CaptureInfo& info) {
    return loop_.recorder().collect(samples, info);
  }
  RuntimeSnapshot snapshot() const { return loop_.snapshot(); }
  const StartResult& last_start() const { return last_start_; }
  const LoopConfig& config() const { return loop_.config(); }

 private:
  void run(StartOptions options, std::atomic<int>* ready);

  RigLoop loop_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  std::atomic<bool> stop_requested_{false};
  std::mutex send_mutex_;
  std::uint64_t next_sequence_ = 1;
  StartResult last_start_{};
};

}  // namespace rt::loop
