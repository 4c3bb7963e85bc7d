// The option parser both EtherCAT tools share (tools/ecat-virtual-rig/command_line.*): values are
// converted whole, and every bad argument exits 2 naming the option and the value.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "tools/ecat-virtual-rig/command_line.hpp"

namespace {

struct Parsed {
  std::string interface_name;
  bool busy_poll = false;
  int fifo = 0;
  double duration_s = 5.0;
  std::uint32_t cycle_us = 0;
  std::int64_t spin_us = 20;
  std::size_t compare_cycles = 100;
};

Parsed parse(std::vector<std::string> args) {
  Parsed p;
  ecat_tools::CommandLine cli("tool", "usage: tool --interface IF");
  cli.option("--interface", p.interface_name);
  cli.flag("--busy-poll", p.busy_poll);
  cli.option("--fifo", p.fifo);
  cli.option("--duration-s", p.duration_s);
  cli.option("--cycle-us", p.cycle_us);
  cli.option("--spin-us", p.spin_us);
  cli.option("--compare-cycles", p.compare_cycles);
  args.insert(args.begin(), "tool");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  cli.parse(static_cast<int>(argv.size()), argv.data());
  return p;
}

}  // namespace

TEST(EcatToolsCommandLine, EveryTypeConvertsAndDefaultsStay) {
  const Parsed p = parse({"--interface", "ecm", "--busy-poll", "--fifo", "80", "--duration-s", "2.5e-1",
                          "--cycle-us", "50", "--spin-us", "-3", "--compare-cycles", "200000"});
  EXPECT_EQ(p.interface_name, "ecm");
  EXPECT_TRUE(p.busy_poll);
  EXPECT_EQ(p.fifo, 80);
  EXPECT_DOUBLE_EQ(p.duration_s, 0.25);
  EXPECT_EQ(p.cycle_us, 50u);
  EXPECT_EQ(p.spin_us, -3);
  EXPECT_EQ(p.compare_cycles, 200000u);
  const Parsed d = parse({});
  EXPECT_FALSE(d.busy_poll);
  EXPECT_DOUBLE_EQ(d.duration_s, 5.0);
}

TEST(EcatToolsCommandLineDeathTest, BadArgumentsExitTwoNamingTheProblem) {
  EXPECT_EXIT(parse({"--bogus"}), ::testing::ExitedWithCode(2), "tool: unknown argument --bogus\nusage: tool");
  EXPECT_EXIT(parse({"--fifo"}), ::testing::ExitedWithCode(2), "--fifo needs a value");
  EXPECT_EXIT(parse({"--fifo", "8x"}), ::testing::ExitedWithCode(2), "bad value for --fifo: \"8x\"");
  EXPECT_EXIT(parse({"--cycle-us", "-50"}), ::testing::ExitedWithCode(2), "bad value for --cycle-us: \"-50\"");
  EXPECT_EXIT(parse({"--duration-s", ""}), ::testing::ExitedWithCode(2), "bad value for --duration-s: \"\"");
  EXPECT_EXIT(parse({"--cycle-us", "99999999999"}), ::testing::ExitedWithCode(2), "bad value for --cycle-us");
}
