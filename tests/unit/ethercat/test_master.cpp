#include <gtest/gtest.h>

#include "rt/bus/ethercat/bench_rig.hpp"
#include "rt/bus/ethercat/in_process_link.hpp"
#include "rt/bus/ethercat/master.hpp"
#include "tests/support/ethercat_machine_config.hpp"

using namespace rt::bus::ethercat;

TEST(MasterBringUp, ReachesOpAndAssignsAddresses) {
  const EthercatConfig config = ecat_test::machine_config();
  BenchRig rig;
  SlaveSegment segment(config, &rig);
  InProcessLink link(segment);
  Master master(link, config);
  const BringUpResult r = master.bring_up();
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.slaves_found, 6u);
  EXPECT_GT(r.frames, 20u);
  for (std::size_t p = 0; p < 6; ++p) {
    EXPECT_EQ(segment.slave(p).state(), AlState::op) << p;
    EXPECT_EQ(segment.slave(p).station_address(), kFirstStationAddress + p);
  }
}

TEST(MasterBringUp, SlaveCountMismatchIsReported) {
  EthercatConfig config = ecat_test::machine_config();
  SlaveSegment segment(config, nullptr);
  config.slaves.pop_back();
  InProcessLink link(segment);
  Master master(link, config);
  const BringUpResult r = master.bring_up();
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.slaves_found, 6u);
  EXPECT_NE(r.error.find("found 6 slaves, config/ethercat.json lists 5"), std::string::npos) << r.error;
}

TEST(MasterBringUp, IdentityMismatchNamesSlaveFieldAndValues) {
  EthercatConfig master_side = ecat_test::machine_config();
  const EthercatConfig slave_side = master_side;
  master_side.slaves[3].product_code = 0x00402099;
  SlaveSegment segment(slave_side, nullptr);
  InProcessLink link(segment);
  Master master(link, master_side);
  const BringUpResult r = master.bring_up();
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.slave, 3);
  EXPECT_NE(r.error.find("levitation_nd_drive"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("product_code 0x00402001, config expects 0x00402099"), std::string::npos) << r.error;
  EXPECT_EQ(segment.slave(3).state(), AlState::init);  // nothing was started
}

TEST(MasterBringUp, SiiSyncManagerLayoutIsChecked) {
  EthercatConfig master_side = ecat_test::machine_config();
  EthercatConfig slave_side = master_side;
  slave_side.slaves[1].input_bytes = 14;  // a drive whose firmware has a longer TxPDO
  SlaveSegment segment(slave_side, nullptr);
  InProcessLink link(segment);
  Master master(link, master_side);
  const BringUpResult r = master.bring_up();
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.slave, 1);
  EXPECT_NE(r.error.find("10 B out / 14 B in, config expects 10 / 12"), std::string::npos) << r.error;
}

TEST(MasterBringUp, RefusedTransitionReportsTheAlStatusCode) {
  EthercatConfig master_side = ecat_test::machine_config();
  EthercatConfig slave_side = master_side;
  slave_side.slaves[5].sm2_start = 0x1200;  // the slave expects its outputs elsewhere: SM2 check fails
  SlaveSegment segment(slave_side, nullptr);
  InProcessLink link(segment);
  Master master(link, master_side);
  const BringUpResult r = master.bring_up();
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.slave, 5);
  EXPECT_EQ(r.al_status_code, al_code::invalid_output_config);
  EXPECT_NE(r.error.find("refused SAFE-OP"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("0x001D (invalid output configuration)"), std::string::npos) << r.error;
}

TEST(MasterBringUp, SurvivesLostFramesByRetrying) {
  const EthercatConfig config = ecat_test::machine_config();
  SlaveSegment segment(config, nullptr);
  InProcessLink link(segment);
  link.drop_next(2);
  Master master(link, config);
  const BringUpResult r = master.bring_up();
  EXPECT_TRUE(r.ok) << r.error;
}

TEST(MasterBringUp, LinkDownIsReported) {
  const EthercatConfig config = ecat_test::machine_config();
  SlaveSegment segment(config, nullptr);
  InProcessLink link(segment);
  link.set_up(false);
  Master master(link, config);
  const BringUpResult r = master.bring_up();
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error, "link is down");
}
