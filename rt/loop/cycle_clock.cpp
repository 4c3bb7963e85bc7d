#include "rt/loop/cycle_clock.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <time.h>

#include <cerrno>
#include <cstring>

namespace rt::loop {

namespace {
timespec to_timespec(std::int64_t ns) {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}
}  // namespace

std::int64_t monotonic_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void WallClock::start() {
  start_ns_ = monotonic_ns() + period_ns_;
  next_index_ = 0;
}

CycleTiming WallClock::wait_next() {
  CycleTiming t;
  std::int64_t deadline = start_ns_ + static_cast<std::int64_t>(next_index_) * period_ns_;
  const std::int64_t now = monotonic_ns();
  if (now > deadline + period_ns_) {
    // Work overran: skip the deadlines already gone, take the next future one.
    const std::int64_t missed = (now - deadline) / period_ns_;
    t.overruns = static_cast<std::uint32_t>(missed);
    next_index_ += static_cast<std::uint64_t>(missed);
    deadline = start_ns_ + static_cast<std::int64_t>(next_index_) * period_ns_;
  }
  const std::int64_t sleep_until = deadline - spin_ns_;
  if (monotonic_ns() < sleep_until) {
    const timespec ts = to_timespec(sleep_until);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
  std::int64_t woke = monotonic_ns();
  while (woke < deadline) woke = monotonic_ns();
  t.cycle = next_index_;
  t.time_s = static_cast<double>(next_index_) * static_cast<double>(period_ns_) * 1e-9;
  t.wake_latency_ns = woke - deadline;
  t.late = t.wake_latency_ns > late_ns_;
  ++next_index_;
  return t;
}

void PacedClock::start() {
  anchor_ns_ = monotonic_ns() + period_ns_;
  anchor_cycle_ = 0;
  cycle_ = 0;
}

CycleTiming PacedClock::wait_next() {
  CycleTiming t;
  const std::int64_t deadline = anchor_ns_ + static_cast<std::int64_t>(cycle_ - anchor_cycle_) * period_ns_;
  std::int64_t now = monotonic_ns();
  if (now < deadline) {
    // Ahead of the wall: sleep until this batch's last cycle is due, then run the batch back to back.
    const std::int64_t batch_due = deadline + static_cast<std::int64_t>(batch_cycles_ - 1) * period_ns_;
    const timespec ts = to_timespec(batch_due);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    now = monotonic_ns();
    t.wake_latency_ns = now - batch_due;
    t.late = t.wake_latency_ns > late_ns_;
  } else if (now - deadline > max_lag_ns_) {
    // A host stall: give the time up (the plant waited with the loop) and restart the schedule.
    t.overruns = static_cast<std::uint32_t>((now - deadline) / period_ns_);
    anchor_ns_ = now;
    anchor_cycle_ = cycle_;
  }
  t.cycle = cycle_;
  t.time_s = static_cast<double>(cycle_) * static_cast<double>(period_ns_) * 1e-9;
  ++cycle_;
  return t;
}

RealtimeReport apply_realtime_settings(const RealtimeOptions& o) {
  RealtimeReport r;
  auto warn = [&r](const char* what, int err) {
    r.warnings += what;
    r.warnings += ": ";
    r.warnings += std::strerror(err);
    r.warnings += "\n";
  };
  if (o.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) r.memory_locked = true;
    else warn("mlockall refused (page faults may add latency; raise RLIMIT_MEMLOCK or run with CAP_IPC_LOCK)", errno);
  }
  if (o.timer_slack_1ns) {
    if (prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL) == 0) r.timer_slack = true;
    else warn("PR_SET_TIMERSLACK 1 ns refused", errno);
  }
  if (o.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(o.cpu, &set);
    const int err = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
    if (err == 0) r.affinity = true;
    else warn("CPU affinity refused", err);
  }
  if (o.fifo_priority > 0) {
    sched_param p{};
    p.sched_priority = o.fifo_priority;
    const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
    if (err == 0) r.fifo = true;
    else warn("SCHED_FIFO refused (running SCHED_OTHER: expect large wake-up latencies; needs CAP_SYS_NICE or rtprio limit)", err);
  }
  return r;
}

}  // namespace rt::loop
