// Why the supervisor's tolerances are what they are (rt/control/supervisor.hpp), checked on the
// twin with its plant on its own time (SimBus::on_advance: a missed deadline lets the rotor move on
// without a control update, as on hardware), the trip in question disabled to watch the physics:
//   - single missed deadlines at three times the default budget's rate keep the rotor levitated
//     within a few µm: the budget (10 % of cycles) trips long before the misses matter;
//   - one stall of twice the stall limit (2 × 100 missed deadlines = 10 ms) still ends inside the
//     position limit: the limit trips with a factor two to spare;
//   - a burst of twice the bus tolerance (2 × 40 lost frames = 4 ms), ridden through on the
//     estimator's model, keeps the rotor well inside the position limit too.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "rt/loop/cycle_clock.hpp"
#include "tests/support/rig_fixture.hpp"

namespace {

using rt::control::RigState;
const rt::model::MachineParameters kMarginsMachine{};

struct OwnTimeTwin {
  rt::bus::sim::SimBus bus;
  rt::loop::RigLoop loop;
  rt::loop::VirtualClock clock;
  OwnTimeTwin()
      : bus(parameters(), rt::bus::sim::StepMode::on_advance),
        loop(config(), bus),
        clock(loop.config().sample_time_s) {
    clock.start();
    EXPECT_TRUE(loop.load_initial_gains(rt_test::radial_gains(kMarginsMachine, rt::design::DesignMethod::lqr),
                                        rt_test::axial_gains(kMarginsMachine), 1)
                    .ok);
  }
  static rt::twin::RigSimParameters parameters() {
    rt::twin::RigSimParameters p;
    p.simulation.seed = 5;
    return p;
  }
  static rt::loop::LoopConfig config() {
    auto c = rt_test::loop_config(kMarginsMachine);
    c.overrun_policy = rt::loop::OverrunPolicy::count_only;  // watch the physics, not the rule
    c.supervisor.bus_errors_to_trip = 1 << 30;
    return c;
  }
  /// One cycle after `missed` missed deadlines; returns the larger end displacement |(x, y)|.
  double cycle(std::uint32_t missed = 0) {
    rt::loop::CycleTiming t = clock.wait_next();
    t.overruns = missed;
    loop.cycle(t);
    rt::telemetry::Sample s;
    while (loop.telemetry().try_pop(s)) {
    }
    const auto& p = loop.last_sample().position_m;
    return std::max(std::hypot(p[0], p[1]), std::hypot(p[2], p[3]));
  }
  void levitate() {
    rt::loop::Command lift;
    lift.type = rt::loop::CommandType::lift;
    loop.commands().try_push(lift);
    for (int k = 0; k < 20000 && loop.state() != RigState::levitating; ++k) cycle();
    ASSERT_EQ(loop.state(), RigState::levitating);
    for (int k = 0; k < 2000; ++k) cycle();
  }
};

}  // namespace

TEST(ToleranceMargins, SingleMissesAtThreeTimesTheBudgetKeepTheRotorUp) {
  OwnTimeTwin twin;
  twin.levitate();
  if (::testing::Test::HasFatalFailure()) return;
  const rt::control::SupervisorConfig d{};
  const double budget = static_cast<double>(d.max_overruns) / d.overrun_window_cycles;  // 10 %
  std::mt19937 random(3);
  std::bernoulli_distribution miss(3.0 * budget);
  double worst_m = 0.0;
  long missed = 0;
  for (int k = 0; k < 40000; ++k) {  // 2 s of loop cycles
    const std::uint32_t m = miss(random) ? 1 : 0;
    missed += m;
    worst_m = std::max(worst_m, twin.cycle(m));
  }
  std::printf("%.0f %% of deadlines missed (%ld): rotor within %.2f um of the centre\n", 100.0 * missed / 40000.0, missed,
              worst_m * 1e6);
  EXPECT_EQ(twin.loop.state(), RigState::levitating);
  EXPECT_EQ(twin.loop.snapshot().touchdowns, 0u);
  EXPECT_LT(worst_m, 10e-6);  // the gain-switch bound of docs/realtime.md: still a healthy levitation
}

TEST(ToleranceMargins, OneStallOfTwiceTheStallLimitEndsInsideThePositionLimit) {
  OwnTimeTwin twin;
  twin.levitate();
  if (::testing::Test::HasFatalFailure()) return;
  const rt::control::SupervisorConfig d{};
  const auto stall = static_cast<std::uint32_t>(2 * d.max_missed_deadlines_in_a_row);
  double worst_m = twin.cycle(stall);
  for (int k = 0; k < 200; ++k) worst_m = std::max(worst_m, twin.cycle());
  const double limit_m = d.position_trip_fraction * kMarginsMachine.backup_clearance_m;
  std::printf("stall of %u missed deadlines (%.1f ms): rotor within %.1f um, position limit %.0f um\n", stall,
              stall * 0.05, worst_m * 1e6, limit_m * 1e6);
  EXPECT_LT(worst_m, limit_m);
  EXPECT_EQ(twin.loop.snapshot().touchdowns, 0u);
}

TEST(ToleranceMargins, ABurstOfTwiceTheBusToleranceIsRiddenThroughInsideThePositionLimit) {
  OwnTimeTwin twin;
  twin.levitate();
  if (::testing::Test::HasFatalFailure()) return;
  const rt::control::SupervisorConfig d{};
  twin.bus.drop_frames(2 * d.bus_errors_to_trip);
  double worst_m = 0.0;
  for (int k = 0; k < 2000; ++k) worst_m = std::max(worst_m, twin.cycle());
  const double limit_m = d.position_trip_fraction * kMarginsMachine.backup_clearance_m;
  std::printf("burst of %d lost frames (%.1f ms): rotor within %.1f um, position limit %.0f um\n", 2 * d.bus_errors_to_trip,
              2 * d.bus_errors_to_trip * 0.05, worst_m * 1e6, limit_m * 1e6);
  EXPECT_EQ(twin.loop.state(), RigState::levitating);
  EXPECT_EQ(twin.loop.snapshot().touchdowns, 0u);
  EXPECT_LT(worst_m, 0.25 * limit_m);
}
