// End to end over real frames: a veth pair inside a user + network namespace of its own
// (`unshare -rn`, removed with the namespace when the shell exits; no other interface or address is
// touched). The virtual rig serves one end, the master probe drives the other, and the script
// injects faults while the cycle runs: the rig's end goes down (lost frames), a slave reports an
// AL error, a drive faults, the master's own end goes down (link down). Every fault must be
// counted, and the segment must be back in OP at the end without any restart.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <unistd.h>

#include "tests/support/network_namespace.hpp"
#include "tests/support/skip_or_fail.hpp"

using nlohmann::json;

namespace {
bool namespaces_allowed(std::string& why) {
  const int rc = std::system("unshare -rn sh -c 'ip link add ecm type veth peer name ecs' >/tmp/ecat_ns_probe.log 2>&1");
  if (rc == 0) return true;
  std::ifstream in("/tmp/ecat_ns_probe.log");
  std::stringstream ss;
  ss << in.rdbuf();
  why = ss.str();
  return false;
}

struct Run {
  json probe;
  json rig;
};

Run run(const std::string& backend, const std::string& tag) {
  const std::string dir = "/tmp/ecat_veth_" + tag + "_" + std::to_string(::getpid());
  const std::string script =
      "set -e\n"
      "ip link add ecm type veth peer name ecs\n"
      "ip link set ecm up\nip link set ecs up\n"
      "'" ECAT_RIG_BIN "' --interface ecs --config '" ECAT_CONFIG_FILE "' --backend " + backend +
      " --slave-error-at-s 2.5 --slave-error-position 2 --drive-fault-at-s 3.3 --drive-fault-drive 3"
      " > " + dir + ".rig.json 2> " + dir + ".rig.err &\n"
      "RIG=$!\n"
      "sleep 0.3\n"
      "( sleep 1.2; ip link set ecs down; sleep 0.25; ip link set ecs up;"
      "  sleep 2.0; ip link set ecm down; sleep 0.25; ip link set ecm up ) &\n"
      "'" ECAT_PROBE_BIN "' --interface ecm --config '" ECAT_CONFIG_FILE "' --duration-s 5.5 --compare-cycles 2000"
      " > " + dir + ".probe.json 2> " + dir + ".probe.err || true\n"
      "kill -TERM $RIG; wait $RIG\n";
  std::ofstream(dir + ".sh") << script;
  const int rc = std::system(("unshare -rn bash " + dir + ".sh").c_str());
  EXPECT_EQ(rc, 0) << test_support::read_text_file(dir + ".rig.err") << test_support::read_text_file(dir + ".probe.err");
  Run r;
  const std::string probe = test_support::read_text_file(dir + ".probe.json");
  const std::string rig = test_support::read_text_file(dir + ".rig.json");
  r.probe = json::parse(probe.empty() ? "{}" : probe, nullptr, false);
  r.rig = json::parse(rig.empty() ? "{}" : rig, nullptr, false);
  std::remove((dir + ".sh").c_str());
  return r;
}

void check(const Run& r) {
  ASSERT_TRUE(r.probe.is_object() && r.probe.contains("bring_up")) << r.probe.dump();
  const json& up = r.probe["bring_up"];
  ASSERT_TRUE(up["ok"].get<bool>()) << up.dump();
  EXPECT_EQ(up["slaves_found"], 6);
  EXPECT_LT(up["seconds_to_op"].get<double>(), 1.0);
  const json& f = r.probe["faults"];
  EXPECT_EQ(f["expected_lrw_wkc"], 16);
  EXPECT_GT(f["frames_lost"].get<int>(), 0) << "rig end down: frames lost";
  EXPECT_GT(f["link_down"].get<int>(), 0) << "master end down: link down";
  EXPECT_GT(f["slave_not_op"].get<int>(), 0) << "AL error on slave 2";
  EXPECT_GE(f["drive_faults"].get<int>(), 1) << "drive fault on torque_d";
  EXPECT_GE(f["trips"].get<int>(), 1);
  EXPECT_GE(f["recoveries"].get<int>(), 1);
  EXPECT_NE(f["al_status_codes"][2], 0) << "slave 2's AL status code (0x001A, or 0x001B after a later watchdog)";
  // Back to normal at the end: mostly ok cycles in the last second, every slave in OP.
  EXPECT_GT(r.probe["ok_fraction_at_end"].get<double>(), 0.5) << r.probe.dump();
  // As the last frame left them (at the rig's exit the SM watchdog may have dropped them since).
  ASSERT_TRUE(r.rig.contains("slave_states_at_last_frame")) << r.rig.dump();
  for (const auto& s : r.rig["slave_states_at_last_frame"]) EXPECT_EQ(s, "OP");
  EXPECT_EQ(r.rig["frames_rejected"], 0);
  std::printf("probe: %s\nrig: %s\n", r.probe.dump().c_str(), r.rig.dump().c_str());
}
}  // namespace

TEST(EthercatVeth, BenchRigOverRealFramesWithEveryFaultAndRecovery) {
  std::string why;
  if (!namespaces_allowed(why)) BC_SKIP_OR_FAIL("kernel refuses unprivileged user/network namespaces: " + why);
  check(run("bench", "bench"));
}

TEST(EthercatVeth, DigitalTwinBehindTheVirtualRig) {
  if (!ECAT_HAVE_TWIN) BC_SKIP_OR_FAIL("built without rt/bus/sim (SimBus): twin backend not available");
  std::string why;
  if (!namespaces_allowed(why)) BC_SKIP_OR_FAIL("kernel refuses unprivileged user/network namespaces: " + why);
  check(run("twin", "twin"));
}
