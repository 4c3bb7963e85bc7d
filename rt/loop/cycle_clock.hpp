#pragma once
/// @file
/// The two clocks that drive the same loop.
///
/// - `VirtualClock`: time advances by one period per cycle, no waiting: as fast as the CPU allows
///   (simulation, step IV, tests). Never late, never overruns.
/// - `WallClock`: CLOCK_MONOTONIC, absolute deadlines t_k = t_0 + k·T, t_0 one period after
///   `start()`. Each wait sleeps with `clock_nanosleep(TIMER_ABSTIME)` until t_k − spin_ns, then spins
///   to t_k (the sleep's wake-up jitter is absorbed by the spin). Wake-up latency = actual wake − t_k. A wake later than `late_ns` counts
///   as a late wake-up; if t_k already passed by a whole period when the wait starts (the previous
///   cycle's work overran), the missed deadlines are skipped, counted as overruns, and the schedule
///   moves to the latest deadline, served at once, less than a period late (no burst of catch-up
///   cycles).
///
/// - `PacedClock`: for a plant that advances one cycle per exchange (rt::bus::PlantTime::per_exchange,
///   the twin). Cycle k's deadline is t_0 + k·T, as for the wall clock, but cycles are never
///   skipped: the cycle index and the loop time are the plant's, and the wall clock only paces them.
///   The clock sleeps only when the loop is ahead of the wall, and then until `batch` cycles are due,
///   which it runs back to back: 20 kHz of control at 1 kHz of wake-ups and no spinning, so a landed
///   twin costs a few per cent of a core instead of half of one. A loop that fell behind catches up
///   at full speed; behind by more than `max_lag_ns` (a host stall) it gives that time up instead: the
///   schedule restarts from now, the experiment simply paused, and the deadlines given up are
///   reported as overruns.
///
/// `apply_realtime_settings` (called once by the loop thread, never in the cycle) asks for SCHED_FIFO,
/// mlockall, CPU affinity and 1 ns timer slack, and reports which were refused as warnings.

#include <cstdint>
#include <string>

namespace rt::loop {

struct CycleTiming {
  std::uint64_t cycle = 0;
  double time_s = 0.0;              ///< loop time of this cycle's deadline, s
  std::int64_t wake_latency_ns = 0; ///< actual wake-up − deadline (0 for the virtual clock)
  bool late = false;                ///< wake-up later than the late threshold
  std::uint32_t overruns = 0;       ///< deadlines missed before this cycle
};

class CycleClock {
 public:
  virtual ~CycleClock() = default;
  /// Sets t_0 (now, for the wall clock). Call once before the first `wait_next`.
  virtual void start() = 0;
  /// Waits for the next deadline and returns its timing.
  virtual CycleTiming wait_next() = 0;
  virtual bool is_virtual() const = 0;
  virtual double period_s() const = 0;
};

class VirtualClock final : public CycleClock {
 public:
  explicit VirtualClock(double period_s) : period_s_(period_s) {}
  void start() override { cycle_ = 0; }
  CycleTiming wait_next() override {
    CycleTiming t;
    t.cycle = cycle_;
    t.time_s = static_cast<double>(cycle_) * period_s_;
    ++cycle_;
    return t;
  }
  bool is_virtual() const override { return true; }
  double period_s() const override { return period_s_; }

 private:
  double period_s_;
  std::uint64_t cycle_ = 0;
};

class WallClock final : public CycleClock {
 public:
  /// @param period_ns cycle period (50 000 for 20 kHz); @param spin_ns spin before each deadline;
  /// @param late_ns wake-up latency above which a cycle counts as a late wake-up.
  explicit WallClock(std::int64_t period_ns = 50'000, std::int64_t spin_ns = 5'000, std::int64_t late_ns = 20'000)
      : period_ns_(period_ns), spin_ns_(spin_ns), late_ns_(late_ns) {}
  void start() override;
  CycleTiming wait_next() override;
  bool is_virtual() const override { return false; }
  double period_s() const override { return static_cast<double>(period_ns_) * 1e-9; }

 private:
  std::int64_t period_ns_;
  std::int64_t spin_ns_;
  std::int64_t late_ns_;
  std::int64_t start_ns_ = 0;
  std::uint64_t next_index_ = 0;
};

class PacedClock final : public CycleClock {
 public:
  /// @param period_ns cycle period; @param batch_cycles cycles run per wake-up when the loop is on
  /// time; @param max_lag_ns lag beyond which a stall is given up rather than caught up;
  /// @param late_ns wake-up latency (behind the batch's deadline) that counts as a late wake-up.
  explicit PacedClock(std::int64_t period_ns = 50'000, std::uint32_t batch_cycles = 20,
                      std::int64_t max_lag_ns = 100'000'000, std::int64_t late_ns = 1'000'000)
      : period_ns_(period_ns), batch_cycles_(batch_cycles < 1 ? 1 : batch_cycles), max_lag_ns_(max_lag_ns),
        late_ns_(late_ns) {}
  void start() override;
  CycleTiming wait_next() override;
  bool is_virtual() const override { return false; }
  double period_s() const override { return static_cast<double>(period_ns_) * 1e-9; }

 private:
  std::int64_t period_ns_;
  std::uint32_t batch_cycles_;
  std::int64_t max_lag_ns_;
  std::int64_t late_ns_;
  std::int64_t anchor_ns_ = 0;        // wall time of cycle anchor_cycle_'s deadline
  std::uint64_t anchor_cycle_ = 0;
  std::uint64_t cycle_ = 0;
};

/// Monotonic time in ns (CLOCK_MONOTONIC).
std::int64_t monotonic_ns();

struct RealtimeOptions {
  int fifo_priority = 80;     ///< SCHED_FIFO priority (1-99); ≤ 0 = don't ask
  int cpu = -1;               ///< CPU to pin the loop thread to; < 0 = don't pin
  bool lock_memory = true;    ///< mlockall(MCL_CURRENT | MCL_FUTURE)
  bool timer_slack_1ns = true;///< prctl(PR_SET_TIMERSLACK, 1)
};

struct RealtimeReport {
  bool fifo = false;
  bool affinity = false;
  bool memory_locked = false;
  bool timer_slack = false;
  std::string warnings;       ///< one line per refused setting, empty when all granted
};

/// Applies the options to the calling thread. Never throws; refusals land in `warnings`.
RealtimeReport apply_realtime_settings(const RealtimeOptions& options);

}  // namespace rt::loop
