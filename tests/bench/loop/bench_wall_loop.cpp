// Wall-clock loop at 50 µs: the full cycle (LQR, levitating on the twin via SimBus) on the realtime
// clock, recording every wake-up latency. Reports p50/p99/p99.9/max, late wake-ups and overruns.
//   bench_wall_loop [--duration_s=60] [--priority=80] [--cpu=1] [--period_us=50] [--spin_us=5]
// Compare with: cyclictest -m -p 80 -i 50 -a 1 -D 60 -q (same period, priority, CPU).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "rt/bus/sim/sim_bus.hpp"
#include "rt/loop/cycle_clock.hpp"
#include "rt/loop/rig_loop.hpp"
#include "tests/support/design_fixture.hpp"

using namespace rt;

namespace {
double flag(int argc, char** argv, const char* name, double fallback) {
  const std::string prefix = std::string("--") + name + "=";
  for (int i = 1; i < argc; ++i)
    if (std::strncmp(argv[i], prefix.c_str(), prefix.size()) == 0) return std::atof(argv[i] + prefix.size());
  return fallback;
}
}  // namespace

int main(int argc, char** argv) {
  const double duration_s = flag(argc, argv, "duration_s", 60.0);
  const int priority = static_cast<int>(flag(argc, argv, "priority", 80));
  const int cpu = static_cast<int>(flag(argc, argv, "cpu", 1));
  const auto period_ns = static_cast<std::int64_t>(flag(argc, argv, "period_us", 50) * 1000);
  const auto spin_ns = static_cast<std::int64_t>(flag(argc, argv, "spin_us", 5) * 1000);

  const model::MachineParameters m{};
  loop::LoopConfig c;
  c.supervisor.clearance_m = m.backup_clearance_m;
  c.supervisor.axial_clearance_m = m.axial.clearance_m;
  c.supervisor.max_overruns = 1 << 30;  // measure, don't trip
  c.telemetry_capacity = 4096;
  bus::sim::SimBus bus(twin::RigSimParameters{});
  loop::RigLoop rig(c, bus);
  rig.load_initial_gains(rt_test::radial_gains(m, design::DesignMethod::lqr, 4.0), rt_test::axial_gains(m), 1);
  loop::Command lift;
  lift.type = loop::CommandType::lift;
  rig.commands().try_push(lift);

  const auto n = static_cast<std::size_t>(duration_s * 1e9 / static_cast<double>(period_ns));
  std::vector<std::int64_t> latency(n, 0);
  std::vector<std::int64_t> work(n, 0);

  loop::RealtimeOptions ro;
  ro.fifo_priority = priority;
  ro.cpu = cpu;
  const loop::RealtimeReport rep = loop::apply_realtime_settings(ro);
  std::printf("realtime: fifo=%d affinity=%d mlockall=%d timerslack=%d\n", rep.fifo, rep.affinity, rep.memory_locked,
              rep.timer_slack);
  if (!rep.warnings.empty()) std::printf("WARNING:\n%s", rep.warnings.c_str());

  loop::WallClock clock(period_ns, spin_ns, 20'000);
  clock.start();
  std::uint64_t overruns = 0, late = 0;
  telemetry::Sample s;
  for (std::size_t k = 0; k < n; ++k) {
    const loop::CycleTiming t = clock.wait_next();
    const std::int64_t t0 = loop::monotonic_ns();
    rig.cycle(t);
    while (rig.telemetry().try_pop(s)) {
    }
    work[k] = loop::monotonic_ns() - t0;
    latency[k] = t.wake_latency_ns;
    overruns += t.overruns;
    late += t.late ? 1 : 0;
  }
  auto pct = [](std::vector<std::int64_t> v, double p) {
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
  };
  std::printf("cycles %zu (%.1f s at %lld us), state %s\n", n, duration_s, static_cast<long long>(period_ns / 1000),
              control::to_string(rig.state()));
  std::printf("wake-up latency us: p50 %.1f  p99 %.1f  p99.9 %.1f  max %.1f\n", pct(latency, 0.5) / 1e3,
              pct(latency, 0.99) / 1e3, pct(latency, 0.999) / 1e3, pct(latency, 1.0) / 1e3);
  std::printf("cycle work us:      p50 %.1f  p99 %.1f  p99.9 %.1f  max %.1f\n", pct(work, 0.5) / 1e3,
              pct(work, 0.99) / 1e3, pct(work, 0.999) / 1e3, pct(work, 1.0) / 1e3);
  std::printf("late wake-ups (>20 us) %llu, overruns (missed deadlines) %llu\n", static_cast<unsigned long long>(late),
              static_cast<unsigned long long>(overruns));
  return 0;
}
