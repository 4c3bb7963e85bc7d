#include "rt/bus/ethercat/keep_alive.hpp"

#include <ctime>

namespace rt::bus::ethercat {

KeepAliveBus::KeepAliveBus(EthercatBus& bus, std::uint32_t cycle_us) : bus_(bus) {
  thread_ = std::thread([this, cycle_us] { keep_alive(cycle_us); });
}

KeepAliveBus::~KeepAliveBus() {
  int expected = keeping;
  phase_.compare_exchange_strong(expected, stop_requested, std::memory_order_acq_rel);
  if (thread_.joinable()) thread_.join();
}

void KeepAliveBus::keep_alive(std::uint32_t cycle_us) {
  const ProcessOutputs safe{};  // zero current, controlword 0 = disable voltage
  ProcessInputs discarded{};
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  while (phase_.load(std::memory_order_acquire) == keeping) {
    bus_.exchange(safe, discarded);
    keep_alive_cycles_.fetch_add(1, std::memory_order_relaxed);
    next.tv_nsec += static_cast<long>(cycle_us) * 1000;
    while (next.tv_nsec >= 1000000000L) {
      next.tv_nsec -= 1000000000L;
      ++next.tv_sec;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
  }
  phase_.store(stopped, std::memory_order_release);
}

void KeepAliveBus::take_over() {
  int expected = keeping;
  phase_.compare_exchange_strong(expected, stop_requested, std::memory_order_acq_rel);
  // Bounded: the thread finishes at most one exchange (receive timeout + send) and one cycle's
  // sleep. Sleeping rather than spinning: a SCHED_FIFO loop thread spinning on the CPU the
  // keep-alive thread waits for would never let it finish. This happens once, in the loop's first
  // cycle, with the rotor landed and no current flowing.
  while (phase_.load(std::memory_order_acquire) != stopped) {
    const timespec pause{0, 20000};
    nanosleep(&pause, nullptr);
  }
  owned_by_loop_ = true;
}

BusStatus KeepAliveBus::exchange(const ProcessOutputs& outputs, ProcessInputs& inputs) {
  if (!owned_by_loop_) take_over();
  return bus_.exchange(outputs, inputs);
}

}  // namespace rt::bus::ethercat
