// Lift-ups through the EtherCAT master: the project's realtime loop (rt::loop::run_liftup, LQR gains
// from the project's own design) runs on EthercatBus while the rig model sits behind the six emulated
// slaves, so every cycle goes through the frame codec, the ESCs' FMMUs, the working-counter checks
// and the CiA 402 words (in-process link, virtual time). Reference: the same lift-up on the same
// model as a direct Bus. The EtherCAT path adds one cycle of pipelining (latency 2 instead of 1), so
// the metrics agree closely, not bit for bit.
#include <gtest/gtest.h>

#include <cstdio>

#include "rt/bus/design_model/design_model_bus.hpp"
#include "rt/bus/ethercat/ethercat_bus.hpp"
#include "rt/bus/ethercat/in_process_link.hpp"
#include "rt/bus/ethercat/slave_segment.hpp"
#include "rt/loop/liftup.hpp"
#include "tests/support/rig_fixture.hpp"
#include "tests/support/ethercat_machine_config.hpp"

using namespace rt;

namespace {
const model::MachineParameters kMachine{};

twin::RigSimParameters twin_params() {
  twin::RigSimParameters p;
  p.simulation.seed = 7;
  return p;
}

void print(const char* name, const loop::LiftupResult& r) {
  for (int e = 0; e < 2; ++e) {
    std::printf("%s %s: overshoot %.2f um, settling %.1f ms, peak %.2f A, steady rms %.3f A, final error %.2f um\n", name,
                e == 0 ? "D " : "ND", r.ends[e].overshoot_m * 1e6, r.ends[e].settling_time_s * 1e3, r.ends[e].peak_current_a,
                r.ends[e].steady_rms_current_a, r.ends[e].final_error_m * 1e6);
  }
  for (const auto& f : r.failures) std::printf("  failure: %s\n", f.c_str());
}

struct ThroughEthercat {
  bus::ethercat::EthercatConfig config = ecat_test::machine_config();
  bus::ethercat::SlaveSegment segment;
  bus::ethercat::InProcessLink link{segment};
  bus::ethercat::EthercatBus bus{link, config};
  explicit ThroughEthercat(bus::Bus& backend) : segment(config, &backend) {}
  void expect_clean_run() {
    const bus::ethercat::FaultSnapshot f = bus.snapshot();
    EXPECT_EQ(f.frames_lost + f.working_counter_low + f.slave_not_op + f.link_down + f.drive_faults, 0u);
    EXPECT_GT(f.cycles, 10000u);
    EXPECT_EQ(segment.application_cycles(), f.cycles);  // every cycle's frame reached the rig exactly once
  }
};

void expect_close(const loop::LiftupResult& r, const loop::LiftupResult& reference) {
  EXPECT_TRUE(r.reached_levitation);
  EXPECT_TRUE(r.pass);
  EXPECT_EQ(r.trip_cause, control::TripCause::none);
  for (int e = 0; e < 2; ++e) {
    EXPECT_NEAR(r.ends[e].steady_rms_current_a, reference.ends[e].steady_rms_current_a, 0.05) << "end " << e;
    EXPECT_NEAR(r.ends[e].overshoot_m, reference.ends[e].overshoot_m, 20e-6) << "end " << e;
    EXPECT_LT(r.ends[e].final_error_m, 5e-6) << "end " << e;
  }
}
}  // namespace

TEST(EthercatLiftUp, LqrLiftUpOnTheDesignModelBehindTheSlavesMatchesTheDirectBus) {
  const auto config = rt_test::loop_config(kMachine);
  const auto radial = rt_test::radial_gains(kMachine, design::DesignMethod::lqr);
  const auto axial = rt_test::axial_gains(kMachine);
  bus::DesignModelBus direct(bus::DesignModelBusConfig{});
  const loop::LiftupResult reference = loop::run_liftup(direct, config, radial, axial);
  print("design model direct  ", reference);
  ASSERT_TRUE(reference.pass) << "the reference lift-up itself fails";

  bus::DesignModelBus behind(bus::DesignModelBusConfig{});
  ThroughEthercat e(behind);
  const bus::ethercat::BringUpResult up = e.bus.start();
  ASSERT_TRUE(up.ok) << up.error;
  const loop::LiftupResult r = loop::run_liftup(e.bus, config, radial, axial);
  print("design model EtherCAT", r);
  expect_close(r, reference);
  e.expect_clean_run();
}

// The twin has a non-collocated ~600 Hz bending mode that the rigid-model LQR with the paper's
// 10x observer destabilises (currents chatter at the limit on SimBus as well); with a 4x observer,
// the low end of the paper's 4-10x and what the server and tests/integration/loop use on the twin,
// the same Bryson design lifts and holds it.
constexpr double kTwinObserverFactor = 4.0;

TEST(EthercatLiftUp, LqrLiftUpOnTheTwinBehindTheSlavesMatchesSimBus) {
  const auto config = rt_test::loop_config(kMachine);
  const auto radial = rt_test::radial_gains(kMachine, design::DesignMethod::lqr, kTwinObserverFactor);
  const auto axial = rt_test::axial_gains(kMachine);
  bus::sim::SimBus behind(twin_params());
  ThroughEthercat e(behind);
  const bus::ethercat::BringUpResult up = e.bus.start();
  ASSERT_TRUE(up.ok) << up.error;
  const loop::LiftupResult r = loop::run_liftup(e.bus, config, radial, axial);
  print("twin EtherCAT", r);
  e.expect_clean_run();

  bus::sim::SimBus direct(twin_params());
  const loop::LiftupResult reference = loop::run_liftup(direct, config, radial, axial);
  print("twin SimBus  ", reference);
  ASSERT_TRUE(reference.pass) << "the reference lift-up on SimBus itself fails (printed above)";
  expect_close(r, reference);
}
