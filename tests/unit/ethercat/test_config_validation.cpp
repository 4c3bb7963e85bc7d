#include <gtest/gtest.h>

#include "rt/bus/ethercat/config.hpp"
#include "tests/support/ethercat_machine_config.hpp"

using namespace rt::bus::ethercat;

TEST(EthercatConfigValidate, MachineConfigIsValid) { EXPECT_EQ(validate(ecat_test::machine_config()), ""); }

TEST(EthercatConfigValidate, ErrorsNameTheFieldAndValue) {
  auto c = ecat_test::machine_config();
  c.slaves[2].input_bytes = 14;
  EXPECT_EQ(validate(c), "slaves[2] (levitation_d_drive).input_bytes: 14 does not match the process image (12)");
  c = ecat_test::machine_config();
  c.slaves[4].role = SlaveRole::axial;
  EXPECT_EQ(validate(c), "slaves[4] (torque_d_drive).role: \"axial\" appears twice");
  c = ecat_test::machine_config();
  c.slaves[1].sm3_start = 0x1005;
  EXPECT_EQ(validate(c), "slaves[1] (axial_drive).sm3_start: 0x1005 overlaps the output area at sm2_start 0x1000");
  c = ecat_test::machine_config();
  c.receive_timeout_us = 60;
  EXPECT_EQ(validate(c), "receive_timeout_us: 60 must be shorter than cycle_us (50)");
  c = ecat_test::machine_config();
  c.slaves.pop_back();
  EXPECT_EQ(validate(c), "slaves: expected 6 entries (5 drives, 1 sensor), got 5");
}

TEST(EthercatConfigLayout, LogicalImageIsOutputsThenInputs) {
  EXPECT_EQ(kLogicalImageBytes, 136u);
  EXPECT_EQ(logical_layout(SlaveRole::axial).output_offset, 0u);
  EXPECT_EQ(logical_layout(SlaveRole::torque_nd).output_offset, 40u);
  EXPECT_EQ(logical_layout(SlaveRole::axial).input_offset, 50u);
  EXPECT_EQ(logical_layout(SlaveRole::torque_nd).input_offset, 98u);
  EXPECT_EQ(logical_layout(SlaveRole::sensor).input_offset, 110u);
}
