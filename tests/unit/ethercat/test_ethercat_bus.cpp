// The master's cyclic exchange in virtual time over the in-process link: working counters,
// CiA 402 enabling through the process image, pipelining latency, and every fault path with
// recovery to OP without a restart.
#include <gtest/gtest.h>

#include <cstdio>

#include "rt/bus/ethercat/bench_rig.hpp"
#include "rt/bus/ethercat/cia402.hpp"
#include "rt/bus/ethercat/ethercat_bus.hpp"
#include "rt/bus/ethercat/in_process_link.hpp"
#include "tests/support/ethercat_machine_config.hpp"

using namespace rt::bus;
using namespace rt::bus::ethercat;

namespace {
// Copies a (possibly packed, misaligned) process-image field so gtest does not bind a reference to it.
template <typename T>
T value(T v) {
  return v;
}

struct Rig {
  EthercatConfig config = [] {
    auto c = ecat_test::machine_config();
    c.consecutive_failures_to_trip = 5;
    return c;
  }();
  BenchRig bench{50e-6, 0.5e-3};
  SlaveSegment segment{config, &bench};
  InProcessLink link{segment};
  EthercatBus bus{link, config};
  ProcessOutputs out{};
  ProcessInputs in{};

  Rig() {
    const BringUpResult r = bus.start();
    EXPECT_TRUE(r.ok) << r.error;
  }
  BusStatus cycle() {
    const BusStatus s = bus.exchange(out, in);
    bus.advance_virtual_time(50e-6);
    return s;
  }
  // Drives every drive to "operation enabled" through the CiA 402 sequence, like the loop would.
  void enable_drives() {
    for (int i = 0; i < 40; ++i) {
      for (std::size_t k = 0; k < kDriveCount; ++k) {
        out.drives[k].controlword = cia402::controlword_toward_enabled(in.drives[k].statusword, out.drives[k].controlword);
      }
      cycle();
    }
    for (std::size_t k = 0; k < kDriveCount; ++k) {
      ASSERT_EQ(cia402::decode(in.drives[k].statusword), cia402::State::operation_enabled) << k;
    }
  }
};
}  // namespace

TEST(EthercatBus, ExpectedWorkingCounterIsThreePerDrivePlusOneForTheSensor) {
  Rig r;
  EXPECT_EQ(r.bus.expected_lrw_wkc(), 16);
  EXPECT_EQ(r.bus.latency_cycles(), 2);
}

TEST(EthercatBus, HundredThousandCyclesWithoutAnyFault) {
  Rig r;
  r.enable_drives();
  for (int i = 0; i < 100000; ++i) {
    r.out.drives[1].current_ref_b_ma = (i / 1000) % 2 ? 1970 : -1970;  // square wave on levitation_d q
    ASSERT_EQ(r.cycle(), BusStatus::ok) << "cycle " << i;
  }
  const FaultSnapshot s = r.bus.snapshot();
  EXPECT_EQ(s.frames_lost + s.working_counter_low + s.slave_not_op + s.link_down + s.drive_faults, 0u);
  EXPECT_EQ(s.last_lrw_wkc, 16);
  EXPECT_FALSE(s.tripped);
  // The current followed the last reference through the first-order drive model (tau = 0.5 ms << 50 ms).
  EXPECT_NEAR(r.in.drives[1].current_b_ma, 1970, 2);
}

TEST(EthercatBus, OutputsReachTheDrivesAndInputsReturnTwoCyclesLater) {
  Rig r;
  r.enable_drives();
  r.bench.set_positions_nm({1, 2, 3, 4, 5});
  for (int i = 0; i < 3; ++i) r.cycle();
  EXPECT_EQ(value(r.in.sensors.position_nm[4]), 5);
  r.out.drives[0].current_ref_a_ma = 1000;
  ASSERT_EQ(r.cycle(), BusStatus::ok);  // cycle k: sent
  EXPECT_EQ(value(r.segment.last_applied_outputs().drives[0].current_ref_a_ma), 1000);  // applied as the frame passed
  EXPECT_EQ(value(r.in.drives[0].current_a_ma), 0);
  r.cycle();  // k+1: reply of k carries inputs sampled before k was applied
  EXPECT_EQ(value(r.in.drives[0].current_a_ma), 0);
  r.cycle();  // k+2: first effect; one step of 1 - exp(-50e-6 / 0.5e-3) = 0.0952
  EXPECT_EQ(value(r.in.drives[0].current_a_ma), 95);
}

TEST(EthercatBus, LostFramesAreCountedAndTheBusCarriesOn) {
  Rig r;
  r.enable_drives();
  r.link.drop_next(1);
  EXPECT_EQ(r.cycle(), BusStatus::ok);  // the lost frame was sent in this cycle
  EXPECT_EQ(r.cycle(), BusStatus::frame_lost);
  EXPECT_EQ(r.cycle(), BusStatus::ok);
  r.link.drop_next_replies(2);
  r.cycle();
  EXPECT_EQ(r.cycle(), BusStatus::frame_lost);
  EXPECT_EQ(r.cycle(), BusStatus::frame_lost);
  EXPECT_EQ(r.cycle(), BusStatus::ok);
  EXPECT_EQ(r.bus.snapshot().frames_lost, 3u);
  EXPECT_FALSE(r.bus.tripped());
}

TEST(EthercatBus, ShortWorkingCounterIsCountedAndKeepsLastInputs) {
  Rig r;
  r.enable_drives();
  r.cycle();
  const std::int32_t before = r.in.sensors.position_nm[1];
  r.segment.slave(0).set_bypassed(true);  // the sensor terminal stops processing
  r.bench.set_positions_nm({0, 777, 0, 0, 0});
  r.cycle();
  EXPECT_EQ(r.cycle(), BusStatus::working_counter_low);
  EXPECT_EQ(r.bus.snapshot().last_lrw_wkc, 15);
  EXPECT_EQ(value(r.in.sensors.position_nm[1]), before);  // inputs of an incomplete frame are not used
  r.segment.slave(0).set_bypassed(false);
  r.cycle();
  EXPECT_EQ(r.cycle(), BusStatus::ok);
  EXPECT_EQ(value(r.in.sensors.position_nm[1]), 777);
  EXPECT_GE(r.bus.snapshot().working_counter_low, 1u);
}

TEST(EthercatBus, SlaveOutOfOpRecoversToOpWithoutRestart) {
  Rig r;
  r.enable_drives();
  r.segment.slave(2).inject_error(AlState::safe_op, 0x001A);  // e.g. a synchronisation error in the drive
  int not_op = 0;
  int cycles_to_ok = 0;
  r.cycle();
  for (int i = 0; i < 20; ++i) {
    const BusStatus s = r.cycle();
    if (s == BusStatus::slave_not_op) ++not_op;
    if (s == BusStatus::ok) {
      cycles_to_ok = i + 1;
      break;
    }
  }
  EXPECT_GT(not_op, 0);
  ASSERT_GT(cycles_to_ok, 0) << "never returned to OP";
  // Pipelined, one step per cycle: detect (BRD) -> read states (FPRD) -> ack -> OP -> first full reply.
  EXPECT_EQ(cycles_to_ok, 5);
  EXPECT_EQ(r.segment.slave(2).state(), AlState::op);
  const FaultSnapshot s = r.bus.snapshot();
  EXPECT_EQ(s.recoveries, 1u);
  EXPECT_EQ(s.al_status_code[2], 0x001A);  // the slave's own code was reported
  EXPECT_GE(s.slave_not_op, 1u);
}

TEST(EthercatBus, SlaveFallingToInitIsReconfiguredAndReturnsToOp) {
  Rig r;
  r.enable_drives();
  // Power glitch on the sensor terminal: back in INIT with SyncManagers and FMMUs cleared.
  r.segment.slave(0).fall_back_to_init();
  bool ok = false;
  int cycles_to_ok = 0;
  for (int i = 0; i < 30 && !ok; ++i) {
    ok = r.cycle() == BusStatus::ok && i > 1;
    cycles_to_ok = i + 1;
  }
  EXPECT_TRUE(ok);
  EXPECT_EQ(cycles_to_ok, 7);  // detect, read, PRE-OP, SM/FMMU + SAFE-OP, OP, first full reply
  EXPECT_EQ(r.segment.slave(0).state(), AlState::op);
  EXPECT_EQ(r.bus.snapshot().recoveries, 1u);
}

TEST(EthercatBus, LinkDownTripsThenRecoversAfterWatchdog) {
  Rig r;
  r.enable_drives();
  r.out.drives[1].current_ref_b_ma = 2000;
  r.cycle();
  r.link.set_up(false);
  for (int i = 0; i < 4000; ++i) EXPECT_EQ(r.cycle(), BusStatus::link_down);  // 200 ms > 100 ms watchdog
  FaultSnapshot s = r.bus.snapshot();
  EXPECT_EQ(s.link_down, 4000u);
  EXPECT_TRUE(s.tripped);
  EXPECT_EQ(s.trips, 1u);
  EXPECT_EQ(r.segment.slave(1).state(), AlState::safe_op);
  EXPECT_EQ(r.segment.slave(1).status_code(), al_code::sm_watchdog);
  r.link.set_up(true);
  bool back = false;
  for (int i = 0; i < 30 && !back; ++i) back = r.cycle() == BusStatus::ok;
  ASSERT_TRUE(back);
  for (std::size_t p = 0; p < 6; ++p) EXPECT_EQ(r.segment.slave(p).state(), AlState::op) << p;
  // Still tripped: the loop keeps commanding enable, so the bus keeps sending safe outputs.
  EXPECT_TRUE(r.bus.tripped());
  r.cycle();
  EXPECT_EQ(value(r.segment.last_applied_outputs().drives[1].current_ref_b_ma), 0);
  EXPECT_EQ(value(r.segment.last_applied_outputs().drives[1].controlword), 0);
  r.bus.clear_trip();
  r.cycle();
  EXPECT_FALSE(r.bus.tripped());
  r.cycle();
  EXPECT_EQ(value(r.segment.last_applied_outputs().drives[1].current_ref_b_ma), 2000);
}

TEST(EthercatBus, DriveFaultIsCountedButIsNotAFailedCycleSoTheOtherDrivesKeepTheirOutputs) {
  // A drive's fault word is the drive's business (the loop's per-drive policy decides what it means),
  // not the bus's: the frames still pass. Counting it as a failed cycle made the bus cut every
  // drive's outputs after a few cycles, dropping a levitated rotor for an idle torque drive's fault.
  Rig r;
  r.enable_drives();
  r.out.drives[1].current_ref_b_ma = 1970;  // levitation_d carries the rotor
  r.out.drives[3].current_ref_b_ma = 500;
  r.bench.inject_drive_fault(DriveIndex::torque_d, 0x2310);
  for (int i = 0; i < 10 * static_cast<int>(r.config.consecutive_failures_to_trip); ++i)
    ASSERT_EQ(r.cycle(), BusStatus::ok) << "cycle " << i;
  FaultSnapshot s = r.bus.snapshot();
  EXPECT_EQ(s.drive_faults, 1u);  // one fault event, however many cycles it lasts
  EXPECT_EQ(s.consecutive_failures, 0u);
  EXPECT_FALSE(s.tripped);
  EXPECT_EQ(s.trips, 0u);
  EXPECT_EQ(value(r.in.drives[3].error_code), 0x2310);
  EXPECT_EQ(value(r.segment.last_applied_outputs().drives[1].current_ref_b_ma), 1970);
  EXPECT_EQ(value(r.segment.last_applied_outputs().drives[1].controlword), controlword::enable_operation);
  // The loop fault-resets the drive (rising edge of bit 7) while the others stay enabled.
  r.out.drives[3] = {controlword::disable_voltage, 0, 0};
  r.cycle();
  r.out.drives[3].controlword = controlword::fault_reset;
  for (int i = 0; i < 4; ++i) r.cycle();
  EXPECT_EQ(r.bench.drive(DriveIndex::torque_d).state(), cia402::State::switch_on_disabled);
  EXPECT_EQ(value(r.in.drives[3].error_code), 0);
  r.out.drives[3].controlword = controlword::disable_voltage;
  r.bench.inject_drive_fault(DriveIndex::torque_d, 0x2310);
  for (int i = 0; i < 4; ++i) r.cycle();
  EXPECT_EQ(r.bus.snapshot().drive_faults, 2u);
  EXPECT_FALSE(r.bus.tripped());
}

TEST(EthercatBus, SafeOutputsAfterATripReleaseWhenTheLoopDisablesEveryDrive) {
  Rig r;
  r.enable_drives();
  r.out.drives[3].current_ref_b_ma = 500;
  r.link.drop_next_replies(r.config.consecutive_failures_to_trip + 2);
  for (std::uint32_t i = 0; i < r.config.consecutive_failures_to_trip + 2; ++i) r.cycle();
  ASSERT_TRUE(r.bus.tripped());
  r.cycle();
  // While tripped every drive receives the safe outputs, whatever the loop writes.
  for (const DriveOutputs& d : r.segment.last_applied_outputs().drives) {
    EXPECT_EQ(value(d.controlword), 0);
    EXPECT_EQ(value(d.current_ref_b_ma), 0);
  }
  // The loop reacts as its supervisor would: disable everything. A fault reset or shutdown passes the
  // safe outputs; enabling does not.
  for (auto& d : r.out.drives) d = {controlword::shutdown, 0, 0};
  r.cycle();
  EXPECT_FALSE(r.bus.tripped());  // healthy and the loop commands nothing that energises a drive
  r.enable_drives();
  r.out.drives[3].current_ref_b_ma = 500;
  r.cycle();
  EXPECT_EQ(value(r.segment.last_applied_outputs().drives[3].current_ref_b_ma), 500);
  EXPECT_EQ(r.bus.snapshot().trips, 1u);
}

TEST(EthercatBus, TripAfterConfiguredConsecutiveLostFramesOnly) {
  Rig r;
  r.enable_drives();
  r.cycle();
  r.link.drop_next(4);  // 4 < 5: no trip
  for (int i = 0; i < 6; ++i) r.cycle();
  EXPECT_FALSE(r.bus.tripped());
  r.link.drop_next(5);
  for (int i = 0; i < 7; ++i) r.cycle();
  EXPECT_TRUE(r.bus.tripped());
  EXPECT_EQ(r.bus.snapshot().trips, 1u);
  EXPECT_EQ(r.bus.snapshot().frames_lost, 9u);
}

TEST(EthercatBus, ReplyLateByAWholeIndexWrapIsNotMistakenForTheCurrentOne) {
  Rig r;
  r.enable_drives();
  r.out.drives[0].current_ref_a_ma = 0;
  r.cycle();
  r.link.hold_next_reply();
  r.cycle();                                  // frame with index i: its reply is held back
  EXPECT_EQ(r.cycle(), BusStatus::frame_lost);
  for (int i = 0; i < 126; ++i) r.cycle();    // indices i+1 .. i+127
  r.out.drives[0].current_ref_a_ma = 3000;
  r.cycle();                                  // index i again (7-bit wrap), new outputs
  r.link.release_held_reply();                // the 128-cycle-old reply arrives first
  EXPECT_EQ(r.cycle(), BusStatus::ok);
  EXPECT_EQ(r.bus.snapshot().stale_frames, 1u);  // recognised by its sequence tag and skipped
  EXPECT_EQ(r.bus.snapshot().frames_lost, 1u);
}
