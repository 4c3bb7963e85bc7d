// KeepAliveBus: between the bring-up and the loop's first cycle a thread keeps exchanging safe
// outputs (so the slaves' SM watchdogs do not drop them out of OP); the loop's first exchange takes
// the bus over and from then on only the loop's exchanges reach it.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "rt/bus/ethercat/bench_rig.hpp"
#include "rt/bus/ethercat/ethercat_bus.hpp"
#include "rt/bus/ethercat/in_process_link.hpp"
#include "rt/bus/ethercat/keep_alive.hpp"
#include "tests/support/ethercat_machine_config.hpp"

using namespace rt::bus;
using namespace rt::bus::ethercat;

namespace {
struct Segment {
  EthercatConfig config = ecat_test::machine_config();
  BenchRig bench{50e-6, 0.5e-3};
  SlaveSegment segment{config, &bench};
  InProcessLink link{segment};
  EthercatBus bus{link, config};
  Segment() {
    const BringUpResult r = bus.start();
    EXPECT_TRUE(r.ok) << r.error;
  }
};
}  // namespace

TEST(EthercatKeepAlive, ExchangesSafeOutputsUntilTheLoopsFirstCycleThenOnlyTheLoops) {
  Segment s;
  KeepAliveBus keep(s.bus, s.config.cycle_us);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (keep.keep_alive_cycles() < 20 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_GE(keep.keep_alive_cycles(), 20u) << "the keep-alive thread exchanges on its own";
  EXPECT_EQ(s.bus.snapshot().cycles, keep.keep_alive_cycles());
  // Safe outputs: no drive was asked to switch on.
  for (std::size_t d = 0; d < kDriveCount; ++d)
    EXPECT_EQ(s.bench.drive(static_cast<DriveIndex>(d)).state(), cia402::State::switch_on_disabled);

  ProcessOutputs out{};
  ProcessInputs in{};
  EXPECT_EQ(keep.exchange(out, in), BusStatus::ok);  // the handover: the frame in flight carries on
  const std::uint64_t kept = keep.keep_alive_cycles();
  const std::uint64_t cycles = s.bus.snapshot().cycles;
  EXPECT_EQ(cycles, kept + 1);
  for (int k = 0; k < 200; ++k) {
    EXPECT_EQ(keep.exchange(out, in), BusStatus::ok);
    keep.advance_virtual_time(50e-6);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(keep.keep_alive_cycles(), kept) << "the thread stopped at the handover";
  EXPECT_EQ(s.bus.snapshot().cycles, cycles + 200);
  EXPECT_EQ(keep.latency_cycles(), 2);
  const FaultSnapshot f = s.bus.snapshot();
  EXPECT_EQ(f.frames_lost + f.working_counter_low + f.slave_not_op + f.link_down, 0u);
}

TEST(EthercatKeepAlive, StopsCleanlyWhenTheLoopNeverStarted) {
  Segment s;
  { KeepAliveBus keep(s.bus, s.config.cycle_us); }
  const std::uint64_t cycles = s.bus.snapshot().cycles;
  std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(s.bus.snapshot().cycles, cycles);
}
