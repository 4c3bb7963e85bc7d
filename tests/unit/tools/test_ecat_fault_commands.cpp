// The virtual rig's fault commands (tools/ecat-virtual-rig/fault_commands.hpp): every verb, and
// every malformed line refused with what is wrong (the rig prints it and carries on).
#include <gtest/gtest.h>

#include "tools/ecat-virtual-rig/fault_commands.hpp"

using ecat_tools::FaultCommand;
using ecat_tools::parse_fault_command;

TEST(FaultCommands, EachVerbParses) {
  FaultCommand c;
  ASSERT_EQ(parse_fault_command("drop-replies 20", c), "");
  EXPECT_EQ(c.kind, FaultCommand::Kind::drop_replies);
  EXPECT_EQ(c.count, 20u);
  ASSERT_EQ(parse_fault_command("drop-frames 3", c), "");
  EXPECT_EQ(c.kind, FaultCommand::Kind::drop_frames);
  ASSERT_EQ(parse_fault_command("  short-wkc 0x5  ", c), "");
  EXPECT_EQ(c.kind, FaultCommand::Kind::short_wkc);
  EXPECT_EQ(c.count, 5u);
  ASSERT_EQ(parse_fault_command("slave-error 2", c), "");
  EXPECT_EQ(c.kind, FaultCommand::Kind::slave_error);
  EXPECT_EQ(c.target, 2u);
  ASSERT_EQ(parse_fault_command("drive-fault 3", c), "");
  EXPECT_EQ(c.kind, FaultCommand::Kind::drive_fault);
  EXPECT_EQ(c.target, 3u);
  EXPECT_EQ(c.code, 0x2310);
  ASSERT_EQ(parse_fault_command("drive-fault 1 0x7500", c), "");
  EXPECT_EQ(c.code, 0x7500);
  ASSERT_EQ(parse_fault_command("overcurrent 4", c), "");
  EXPECT_EQ(c.kind, FaultCommand::Kind::overcurrent);
  EXPECT_EQ(c.target, 4u);
}

TEST(FaultCommands, MalformedLinesAreRefusedWithTheReasonAndChangeNothing) {
  FaultCommand c;
  c.count = 77;
  EXPECT_EQ(parse_fault_command("", c), "empty command");
  EXPECT_EQ(parse_fault_command("reboot", c), "unknown command 'reboot'");
  EXPECT_EQ(parse_fault_command("drop-replies", c), "drop-replies: missing frame count");
  EXPECT_EQ(parse_fault_command("drop-replies 5x", c), "drop-replies: frame count '5x' is not an integer in 0..1000000");
  EXPECT_EQ(parse_fault_command("drop-replies -1", c), "drop-replies: frame count '-1' is not an integer in 0..1000000");
  EXPECT_EQ(parse_fault_command("slave-error 6", c), "slave-error: slave position '6' is not an integer in 0..5");
  EXPECT_EQ(parse_fault_command("drive-fault 5", c), "drive-fault: drive index '5' is not an integer in 0..4");
  EXPECT_EQ(parse_fault_command("drive-fault 1 0", c), "drive-fault: error code 0 is not a fault");
  EXPECT_EQ(parse_fault_command("drive-fault 1 0x10000", c), "drive-fault: error code '0x10000' is not an integer in 0..65535");
  EXPECT_EQ(parse_fault_command("overcurrent 1 2", c), "overcurrent: unexpected '2'");
  EXPECT_EQ(parse_fault_command("short-wkc 3 4", c), "short-wkc: unexpected '4'");
  EXPECT_EQ(c.count, 77u);  // untouched
}
