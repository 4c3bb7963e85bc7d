#include "rt_setup.hpp"

#include <cerrno>
#include <csignal>
#include <cstring>
#include <ctime>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>

#include "rt/bus/ethercat/link.hpp"

namespace ecat_tools {
std::atomic<bool> g_stop{false};

namespace {
void on_signal(int) { g_stop.store(true); }
}  // namespace

void install_stop_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

std::string try_realtime(int priority) {
  std::string what;
  // SCHED_OTHER threads get 50 µs of timer slack by default: a whole cycle. 1 ns asks for none.
  if (prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL) == 0) what += "timer slack 1 ns, ";
  if (priority > 0) {
    sched_param p{};
    p.sched_priority = priority;
    if (sched_setscheduler(0, SCHED_FIFO, &p) == 0) {
      what += "SCHED_FIFO " + std::to_string(priority);
    } else {
      what += std::string("SCHED_OTHER (SCHED_FIFO refused: ") + std::strerror(errno) + ")";
    }
  } else {
    what += "SCHED_OTHER";
  }
  // MCL_CURRENT only: with MCL_FUTURE a small RLIMIT_MEMLOCK (user namespaces) turns every later
  // allocation into bad_alloc. Callers allocate everything first, then lock.
  if (mlockall(MCL_CURRENT) == 0) {
    what += ", memory locked";
  } else {
    what += std::string(", mlockall refused: ") + std::strerror(errno);
  }
  return what;
}

void sleep_until(std::int64_t deadline_ns, std::int64_t spin_ns) {
  const std::int64_t wake = deadline_ns - spin_ns;
  if (rt::bus::ethercat::monotonic_ns() < wake) {
    timespec ts{static_cast<time_t>(wake / 1000000000LL), static_cast<long>(wake % 1000000000LL)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
  while (rt::bus::ethercat::monotonic_ns() < deadline_ns) {
  }
}
}  // namespace ecat_tools
