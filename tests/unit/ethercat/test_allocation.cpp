// Proves the cyclic path allocates nothing: every heap allocation is counted, and thousands
// of exchange cycles (healthy, lost frames, recovery from a slave error, trip) must not move the
// counter. Covers the master and the emulated slaves behind the in-process link.
#include <gtest/gtest.h>

#include "rt/bus/ethercat/bench_rig.hpp"
#include "rt/bus/ethercat/ethercat_bus.hpp"
#include "rt/bus/ethercat/in_process_link.hpp"
#include "tests/support/ethercat_machine_config.hpp"
#include "tests/support/allocation_counter.hpp"

using namespace rt::bus;
using namespace rt::bus::ethercat;

TEST(EthercatAllocation, CyclesIncludingFaultsAndRecoveryDoNotAllocate) {
  EthercatConfig config = ecat_test::machine_config();
  config.consecutive_failures_to_trip = 3;
  BenchRig bench;
  SlaveSegment segment(config, &bench);
  InProcessLink link(segment);
  EthercatBus bus(link, config);
  ASSERT_TRUE(bus.start().ok);
  ProcessOutputs out{};
  ProcessInputs in{};
  const test_support::AllocationCounter allocations;
  for (int i = 0; i < 20000; ++i) {
    if (i == 5000) link.drop_next(5);                                     // lost frames -> trip
    if (i == 8000) segment.slave(3).inject_error(AlState::safe_op, 0x1B);  // recovery datagrams
    if (i == 12000) bus.clear_trip();
    out.drives[2].current_ref_a_ma = i;
    bus.exchange(out, in);
    bus.advance_virtual_time(50e-6);
  }
  EXPECT_EQ(allocations.count(), 0u);
  const FaultSnapshot s = bus.snapshot();
  EXPECT_EQ(s.frames_lost, 5u);
  EXPECT_EQ(s.recoveries, 1u);
  EXPECT_EQ(s.trips, 2u);  // 5 lost frames, then >= 3 cycles of the slave out of OP
  EXPECT_GT(test_support::allocations_so_far(), 0u);  // the counter does count (bring-up allocated)
}
