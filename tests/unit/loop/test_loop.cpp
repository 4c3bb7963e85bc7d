#include <gtest/gtest.h>

#include <sys/resource.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <new>
#include <thread>
#include <vector>

#include "rt/bus/design_model/design_model_bus.hpp"
#include "rt/loop/cycle_clock.hpp"
#include "rt/loop/frame_transform.hpp"
#include "rt/loop/rig_loop.hpp"
#include "rt/loop/rig_runtime.hpp"
#include "tests/support/allocation_counter.hpp"
#include "tests/support/design_fixture.hpp"


using namespace rt;
using control::RigState;

namespace {
struct Rig {
  model::MachineParameters machine{};
  bus::DesignModelBus bus;
  loop::LoopConfig config;
  loop::RigLoop loop;
  loop::VirtualClock clock;
  static loop::LoopConfig make_config(const model::MachineParameters& m) {
    loop::LoopConfig c;
    c.supervisor.clearance_m = m.backup_clearance_m;
    c.supervisor.axial_clearance_m = m.axial.clearance_m;
    c.telemetry_capacity = 256;
    c.pretrigger_samples = 200;
    c.posttrigger_samples = 50;
    return c;
  }
  Rig()
      : bus(bus::DesignModelBusConfig{}), config(make_config(machine)), loop(config, bus), clock(machine.sample_time_s) {
    clock.start();
  }
  void run(int cycles, bool drain = true) {
    telemetry::Sample s;
    for (int k = 0; k < cycles; ++k) {
      loop.cycle(clock.wait_next());
      if (drain)
        while (loop.telemetry().try_pop(s)) {
        }
    }
  }
  bool send(loop::Command c, const char** reason = nullptr) {
    loop.commands().try_push(c);
    run(1);
    loop::CommandResult r;
    bool accepted = false;
    while (loop.results().try_pop(r)) {
      accepted = r.accepted;
      if (reason) *reason = r.reason;
    }
    return accepted;
  }
};
}  // namespace

TEST(FrameTransform, DqXyRoundTripAndInverseOfTheTwinForceConvention) {
  const double theta = 0.7;
  const loop::DqPair dq = loop::xy_to_dq({1.0, 2.0}, theta);
  const loop::XyPair xy = loop::dq_to_xy(dq, theta);
  EXPECT_NEAR(xy.x, 1.0, 1e-15);
  EXPECT_NEAR(xy.y, 2.0, 1e-15);
  // twin: F = K_i (i_d + j i_q) e^{jθ_e}; feeding the loop's dq gives back the demanded xy direction
  const double fx = std::cos(theta) * dq.d - std::sin(theta) * dq.q;
  const double fy = std::sin(theta) * dq.d + std::cos(theta) * dq.q;
  EXPECT_NEAR(fx, 1.0, 1e-15);
  EXPECT_NEAR(fy, 2.0, 1e-15);
  loop::LevitationFrame f;
  EXPECT_NEAR(loop::electrical_angle(f, 0.5), 1.0, 1e-15);  // p = 2
}

TEST(VirtualClock, AdvancesOnePeriodPerCycleWithoutWaiting) {
  loop::VirtualClock c(50e-6);
  c.start();
  loop::CycleTiming t;
  for (int i = 0; i < 1000; ++i) t = c.wait_next();
  EXPECT_EQ(t.cycle, 999u);
  EXPECT_NEAR(t.time_s, 999 * 50e-6, 1e-12);
  EXPECT_EQ(t.overruns, 0u);
}

// Every wait is checked against the test's own clock readings, so the checks hold at any load: a
// preempted test only widens the measured intervals. start() puts cycle 0's deadline one period
// ahead, so cycle k's deadline is d_k = t_start + (k + 1)·T, and the checks for each cycle are:
// - the schedule: k = previous k + 1 + overruns (a missed deadline is counted, never served late
//   in a burst), and d_k lies less than one period before the call (no stale deadline served);
// - the latency: woke − d_k, bracketed by the clock readings around start() and the wait.
TEST(WallClock, ReportsEveryDeadlineItsLatencyAndEachMissedDeadline) {
  constexpr std::int64_t kPeriod = 200'000, kLate = 20'000;
  loop::WallClock c(kPeriod, 20'000, kLate);
  const std::int64_t s0 = loop::monotonic_ns();
  c.start();
  const std::int64_t s1 = loop::monotonic_ns();
  std::uint64_t previous_cycle = 0;
  std::uint64_t overruns = 0, waits = 0;
  bool first = true;
  // Busy work after a wait, then the next wait, checked.
  auto wait_after_work = [&](std::int64_t work_ns) {
    const std::int64_t w0 = loop::monotonic_ns();
    while (loop::monotonic_ns() - w0 < work_ns) {
    }
    const std::int64_t before = loop::monotonic_ns();
    const loop::CycleTiming t = c.wait_next();
    const std::int64_t after = loop::monotonic_ns();
    ++waits;
    overruns += t.overruns;
    const std::int64_t offset = static_cast<std::int64_t>(t.cycle + 1) * kPeriod;  // d_k − t_start
    EXPECT_EQ(t.cycle, first ? t.overruns : previous_cycle + 1 + t.overruns) << "wait " << waits;
    EXPECT_DOUBLE_EQ(t.time_s, static_cast<double>(t.cycle) * kPeriod * 1e-9);
    EXPECT_GE(s1 + offset, before - kPeriod) << "wait " << waits << ": a deadline more than a period old was served";
    EXPECT_GE(t.wake_latency_ns, 0);
    EXPECT_GE(t.wake_latency_ns, before - s1 - offset) << "wait " << waits;
    EXPECT_LE(t.wake_latency_ns, after - s0 - offset) << "wait " << waits;
    EXPECT_EQ(t.late, t.wake_latency_ns > kLate);
    previous_cycle = t.cycle;
    first = false;
    return t;
  };
  for (int i = 0; i < 20; ++i) wait_after_work(0);
  // 1.5 periods of work: the next deadline passed half a period before the wait began (unless the
  // test was preempted past the one after it, which the checks above then cover as an overrun).
  const loop::CycleTiming half_late = wait_after_work(3 * kPeriod / 2);
  if (half_late.overruns == 0) {
    EXPECT_GE(half_late.wake_latency_ns, kPeriod / 2);
    EXPECT_TRUE(half_late.late);
  }
  // 1 ms of work: at least 4 deadlines missed and counted, none of them served.
  const loop::CycleTiming skipped = wait_after_work(5 * kPeriod);
  EXPECT_GE(skipped.overruns, 4u);
  // Every deadline up to the last is either served once or counted once as an overrun.
  EXPECT_EQ(previous_cycle + 1, waits + overruns);
}

// The twin's clock: contiguous cycles, paced to the wall, one wake-up per batch of cycles, and a
// stall longer than the lag limit given up (reported as overruns) instead of caught up.
TEST(PacedClock, RunsCyclesInBatchesAtTheWallRateWithoutSkippingAny) {
  loop::PacedClock c(50'000, 20, 100'000'000);
  c.start();
  rusage before{};
  getrusage(RUSAGE_THREAD, &before);
  const std::int64_t t0 = loop::monotonic_ns();
  loop::CycleTiming t;
  std::uint32_t overruns = 0;
  for (std::uint64_t k = 0; k < 2000; ++k) {
    t = c.wait_next();
    ASSERT_EQ(t.cycle, k);
    overruns += t.overruns;
  }
  const double elapsed_s = static_cast<double>(loop::monotonic_ns() - t0) * 1e-9;
  rusage after{};
  getrusage(RUSAGE_THREAD, &after);
  EXPECT_NEAR(t.time_s, 1999 * 50e-6, 1e-12);
  EXPECT_EQ(overruns, 0u);
  EXPECT_GE(elapsed_s, 0.095) << "2000 cycles of 50 µs are not run faster than the wall";
  // One sleep per batch of 20 (a loaded machine only makes the loop fall behind and sleep less).
  EXPECT_LE(after.ru_nvcsw - before.ru_nvcsw, 2000 / 20 + 5);
}

TEST(PacedClock, AStallBeyondTheLagLimitIsGivenUpAndReportedNotCaughtUp) {
  loop::PacedClock c(50'000, 20, 20'000'000);  // give up lags over 20 ms
  c.start();
  for (int k = 0; k < 40; ++k) c.wait_next();
  std::this_thread::sleep_for(std::chrono::milliseconds(60));  // a host stall
  const loop::CycleTiming stalled = c.wait_next();
  EXPECT_EQ(stalled.cycle, 40u);  // no cycle skipped: the plant's time is the cycle count
  EXPECT_GE(stalled.overruns, 1000u);  // ≥ 50 ms of 50 µs deadlines given up
  const std::int64_t t0 = loop::monotonic_ns();
  for (int k = 0; k < 100; ++k) EXPECT_EQ(c.wait_next().overruns, 0u);
  EXPECT_GE(loop::monotonic_ns() - t0, 4'000'000) << "paced again from now, not racing to catch up";
}

TEST(RigLoop, RefusesLiftWithoutGainsAndReportsTheReason) {
  Rig rig;
  loop::Command lift;
  lift.type = loop::CommandType::lift;
  const char* why = nullptr;
  EXPECT_FALSE(rig.send(lift, &why));
  ASSERT_NE(why, nullptr);
  EXPECT_NE(std::string(why).find("gain"), std::string::npos);
  EXPECT_EQ(rig.loop.state(), RigState::landed);
}

TEST(AllocationCounter, CountsAHeapAllocation) {
  const test_support::AllocationCounter allocations;
  {
    std::vector<int> v(100);
    v[50] = static_cast<int>(allocations.count());
    volatile int sink = v[50];
    (void)sink;
  }
  EXPECT_GE(allocations.count(), 1u);  // the vector's buffer: the counter is live
}

TEST(RigLoop, ZeroHeapAllocationsAcrossThousandsOfCycles) {
  Rig rig;
  const auto radial = rt_test::radial_gains(rig.machine, design::DesignMethod::lqr);
  ASSERT_TRUE(rig.loop.load_initial_gains(radial, rt_test::axial_gains(rig.machine), 1).ok);
  rig.run(10);
  loop::Command lift;
  lift.type = loop::CommandType::lift;
  rig.loop.commands().try_push(lift);
  loop::Command swap;  // a gain switch travels through the ring and is applied inside the cycle
  swap.type = loop::CommandType::load_gains;
  swap.radial = radial;
  swap.gain_set_id = 2;
  telemetry::Sample s;
  loop::CommandResult r;
  loop::Event e;
  const test_support::AllocationCounter allocations;
  for (int k = 0; k < 6000; ++k) {  // 0.3 s: lift-up, levitation, gain swap, trip, touchdown capture
    if (k == 3000) rig.loop.commands().try_push(swap);
    if (k == 4000) {
      loop::Command trip;
      trip.type = loop::CommandType::trip;
      rig.loop.commands().try_push(trip);
    }
    rig.loop.cycle(rig.clock.wait_next());
    while (rig.loop.telemetry().try_pop(s)) {
    }
    while (rig.loop.results().try_pop(r)) {
    }
    while (rig.loop.events().try_pop(e)) {
    }
  }
  EXPECT_EQ(allocations.count(), 0u);
  const loop::RuntimeSnapshot snap = rig.loop.snapshot();
  EXPECT_EQ(snap.state, RigState::tripped);
  EXPECT_EQ(snap.last_trip_cause, control::TripCause::commanded);
  EXPECT_EQ(snap.gain_set_id, 2u);
  EXPECT_GE(snap.captures, 1u);
}

TEST(RigLoop, TelemetryIsDroppedAndCountedWhenNobodyDrains) {
  Rig rig;
  rig.run(1000, /*drain=*/false);
  const loop::RuntimeSnapshot snap = rig.loop.snapshot();
  EXPECT_EQ(snap.cycles, 1000u);
  EXPECT_EQ(snap.dropped_telemetry, 1000u - rig.loop.telemetry().capacity());
}

TEST(RigRuntime, ThreadedVirtualRunAcceptsAndRefusesCommandsWithReasons) {
  model::MachineParameters m;
  bus::DesignModelBus bus(bus::DesignModelBusConfig{});
  loop::LoopConfig c = Rig::make_config(m);
  loop::RigRuntime rt(c, bus);
  ASSERT_TRUE(rt.load_initial_gains(rt_test::radial_gains(m, design::DesignMethod::lqr), rt_test::axial_gains(m), 7).ok);
  loop::Command land;
  land.type = loop::CommandType::land;
  EXPECT_EQ(rt.send(land).reason, "loop not running");
  loop::StartOptions o;
  o.clock = loop::ClockKind::virtual_fast;
  ASSERT_TRUE(rt.start(o).ok);
  loop::SendResult r = rt.send(land);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason, "already landed");
  loop::Command lift;
  lift.type = loop::CommandType::lift;
  r = rt.send(lift);
  EXPECT_TRUE(r.accepted) << r.reason;
  // drain telemetry on this thread (the server's role) until levitating or 2 s of wall time
  telemetry::Sample s;
  const auto t_end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (rt.snapshot().state != RigState::levitating && std::chrono::steady_clock::now() < t_end) {
    while (rt.telemetry().try_pop(s)) {
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  const loop::RuntimeSnapshot snap = rt.snapshot();
  EXPECT_EQ(snap.state, RigState::levitating);
  EXPECT_EQ(snap.gain_set_id, 7u);
  loop::Command trip;
  trip.type = loop::CommandType::trip;
  EXPECT_TRUE(rt.send(trip).accepted);
  rt.stop();
  EXPECT_FALSE(rt.running());
  EXPECT_EQ(rt.snapshot().state, RigState::tripped);
  EXPECT_EQ(rt.snapshot().last_trip_cause, control::TripCause::commanded);
}

namespace {
/// A design-model bus whose exchange can be held (the loop thread stalls inside its cycle, as a
/// descheduled loop on a loaded machine would), to test what senders see while the loop does not run.
class HoldableBus final : public bus::Bus {
 public:
  HoldableBus() : inner_(bus::DesignModelBusConfig{}) {}
  bus::BusStatus exchange(const bus::ProcessOutputs& outputs, bus::ProcessInputs& inputs) override {
    while (held_.load()) std::this_thread::sleep_for(std::chrono::microseconds(100));
    return inner_.exchange(outputs, inputs);
  }
  void advance_virtual_time(double dt_s) override { inner_.advance_virtual_time(dt_s); }
  int latency_cycles() const override { return inner_.latency_cycles(); }
  void hold(bool on) { held_.store(on); }

 private:
  bus::DesignModelBus inner_;
  std::atomic<bool> held_{false};
};

loop::Command command(loop::CommandType type) {
  loop::Command c;
  c.type = type;
  return c;
}

/// A running virtual-time runtime on a HoldableBus, with gains loaded, its loop held in an exchange.
struct HeldRuntime {
  model::MachineParameters m;
  HoldableBus bus;
  loop::RigRuntime rt{Rig::make_config(m), bus};
  HeldRuntime() {
    EXPECT_TRUE(rt.load_initial_gains(rt_test::radial_gains(m, design::DesignMethod::lqr), rt_test::axial_gains(m), 7).ok);
    loop::StartOptions o;
    o.clock = loop::ClockKind::virtual_fast;
    EXPECT_TRUE(rt.start(o).ok);
    bus.hold(true);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // the loop is inside a held exchange
  }
};
}  // namespace

TEST(RigLoop, ALiftCarryingGainsThatIsRefusedLeavesTheLoadedGainsAsTheyWere) {
  Rig rig;
  const auto radial = rt_test::radial_gains(rig.machine, design::DesignMethod::lqr);
  ASSERT_TRUE(rig.loop.load_initial_gains(radial, rt_test::axial_gains(rig.machine), 1).ok);
  rig.run(5);
  ASSERT_TRUE(rig.send(command(loop::CommandType::trip)));
  loop::Event e;
  while (rig.loop.events().try_pop(e)) {
  }
  loop::Command lift = command(loop::CommandType::lift);
  lift.with_gains = true;
  lift.radial = radial;
  lift.axial = rt_test::axial_gains(rig.machine);
  lift.has_axial = true;
  lift.gain_set_id = 2;
  const char* why = nullptr;
  EXPECT_FALSE(rig.send(lift, &why));
  EXPECT_STREQ(why, "tripped: reset first");
  EXPECT_EQ(rig.loop.snapshot().gain_set_id, 1u) << "a refused lift switched the gain set";
  while (rig.loop.events().try_pop(e)) EXPECT_NE(e.kind, loop::EventKind::gains_switched);

  ASSERT_TRUE(rig.send(command(loop::CommandType::reset)));
  rig.run(5);
  EXPECT_TRUE(rig.send(lift, &why)) << why;
  EXPECT_EQ(rig.loop.state(), RigState::lifting);
  EXPECT_EQ(rig.loop.snapshot().gain_set_id, 2u);
  bool switched = false;
  while (rig.loop.events().try_pop(e)) switched = switched || e.kind == loop::EventKind::gains_switched;
  EXPECT_TRUE(switched);
}

TEST(RigLoop, ARequestedTripIsAppliedAtTheNextBoundaryAheadOfQueuedCommands) {
  Rig rig;
  ASSERT_TRUE(rig.loop.load_initial_gains(rt_test::radial_gains(rig.machine, design::DesignMethod::lqr),
                                          rt_test::axial_gains(rig.machine), 1).ok);
  rig.run(5);
  for (int k = 0; k < 6; ++k) ASSERT_TRUE(rig.loop.commands().try_push(command(loop::CommandType::land)));
  const std::uint64_t request = rig.loop.request_trip();
  const std::uint64_t cycle = rig.loop.snapshot().cycles;
  rig.run(1);
  EXPECT_GE(rig.loop.trips_applied(), request);
  EXPECT_EQ(rig.loop.trip_applied_cycle(), cycle);
  EXPECT_EQ(rig.loop.state(), RigState::tripped);
  EXPECT_EQ(rig.loop.snapshot().last_trip_cause, control::TripCause::commanded);
  loop::Command left;
  int queued = 0;
  while (rig.loop.commands().try_pop(left)) ++queued;
  EXPECT_EQ(queued, 6 - rig.config.commands_per_cycle) << "the trip waited for queued commands";
}

TEST(RigRuntime, ACommandTheLoopDoesNotTakeInTimeIsWithdrawnAndNeverApplied) {
  HeldRuntime held;
  auto& bus = held.bus;
  auto& rt = held.rt;
  loop::SendResult r = rt.send(command(loop::CommandType::lift), std::chrono::milliseconds(50));
  EXPECT_EQ(r.outcome, loop::SendOutcome::not_taken) << r.reason;
  EXPECT_FALSE(r.accepted);
  bus.hold(false);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(rt.snapshot().state, RigState::landed) << "a withdrawn lift was applied";
  // The next command gets its own answer, not the withdrawn one's.
  r = rt.send(command(loop::CommandType::land));
  EXPECT_EQ(r.outcome, loop::SendOutcome::refused);
  EXPECT_EQ(r.reason, "already landed");
  rt.stop();
}

TEST(RigRuntime, ACommandTakenAfterAStallGetsTheLoopsRealAnswerAndATripDoesNotWaitForIt) {
  HeldRuntime held;
  auto& bus = held.bus;
  auto& rt = held.rt;
  loop::SendResult lifted;
  std::thread sender([&] { lifted = rt.send(command(loop::CommandType::lift)); });  // default bound: 5 s
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // longer than the old 200 ms bound
  loop::SendResult tripped;
  std::thread tripper([&] { tripped = rt.trip(); });  // while the sender holds the send mutex
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  bus.hold(false);
  sender.join();
  tripper.join();
  // Both reach the same cycle boundary: the trip first, so the loop's real answer to the lift,
  // given after a stall longer than any fixed short bound, is its refusal.
  EXPECT_EQ(tripped.outcome, loop::SendOutcome::accepted) << tripped.reason;
  EXPECT_EQ(lifted.outcome, loop::SendOutcome::refused) << lifted.reason;
  EXPECT_EQ(lifted.reason, "tripped: reset first");
  EXPECT_EQ(tripped.cycle, lifted.cycle);
  EXPECT_GT(tripped.answered_monotonic_ns, 0);
  rt.stop();
  EXPECT_EQ(rt.snapshot().state, RigState::tripped);
}
