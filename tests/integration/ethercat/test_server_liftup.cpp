// The commissioning server on EtherCAT, end to end over real frames: this test process enters a
// network namespace of its own (with a user namespace too when not root, as `unshare -rn`), makes a
// veth pair there, runs
// `ecat-virtual-rig` (six emulated slaves with the digital twin behind them, the twin's truth from
// config/rig-sim.json) on one end and `bc-server --rig ethercat:ecm --rig-clock virtual` on the
// other, and drives the server over REST on the namespace's loopback. Virtual clock = lockstep
// (rt::bus::ethercat::CycleTiming): every loop cycle is one real round trip of the cyclic frame and
// the twin steps once per frame, so the physics is the same however loaded the machine is (as the
// sim rig's server test runs on the virtual clock); the wall-clock mode is the hardware's and is
// measured by ecat-master-probe instead.
//   state shows the segment (6 slaves in OP, link up) → LQR design → lift-up → levitating, then the
//   run's metrics: each end within a few µm of the centre carrying the ≈ 1.97 A gravity current →
//   the rig process stalls 0.3 s while levitated: frames lost and slaves out of OP are counted, the
//   slaves come back to OP on their own and the loop rides it through (no trip) → a drive's fault
//   word (SIGUSR1 to the rig): trip, cause drive_fault, counted → reset → a full lift-up without
//   restarting anything → land; the master's own link taken down is reported as link down.
//   With the rig in --lockstep too, stopping the server pauses the experiment and a link outage
//   passes at the cycle rate (EthercatServerLockstep).
// Nothing outside the namespace is touched; it vanishes with this process.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/child_process.hpp"
#include "tests/support/network_namespace.hpp"
#include "tests/support/skip_or_fail.hpp"

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

using test_support::Child;

constexpr const char* kOperator = "operator-token-ecat-0123456789";

int free_loopback_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof(a);
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    if (fd >= 0) ::close(fd);
    return -1;
  }
  ::close(fd);
  return ntohs(a.sin_port);
}

struct Reply {
  int status = 0;
  json body;
  std::string text;
};

std::string dechunk(const std::string& body) {
  std::string out;
  std::size_t at = 0;
  while (at < body.size()) {
    const std::size_t eol = body.find("\r\n", at);
    if (eol == std::string::npos) break;
    const std::size_t n = std::stoul(body.substr(at, eol - at), nullptr, 16);
    if (n == 0) break;
    out += body.substr(eol + 2, n);
    at = eol + 2 + n + 2;
  }
  return out;
}

/// One HTTP/1.1 request on 127.0.0.1:port (Connection: close), JSON body in and out.
Reply http(int port, const std::string& method, const std::string& path, const json& body = nullptr,
           const std::string& token = kOperator) {
  Reply r;
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  timeval timeout{30, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) {
    ::close(fd);
    return r;
  }
  const std::string payload = body.is_null() ? "" : body.dump();
  std::string request = method + " " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n";
  if (!token.empty()) request += "Authorization: Bearer " + token + "\r\n";
  if (!body.is_null()) request += "Content-Type: application/json\r\n";
  request += "Content-Length: " + std::to_string(payload.size()) + "\r\n\r\n" + payload;
  for (std::size_t sent = 0; sent < request.size();) {
    const ssize_t n = ::send(fd, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;
    sent += static_cast<std::size_t>(n);
  }
  std::string response;
  char buffer[8192];
  for (ssize_t n; (n = ::recv(fd, buffer, sizeof(buffer), 0)) > 0;) response.append(buffer, static_cast<std::size_t>(n));
  ::close(fd);
  const std::size_t head_end = response.find("\r\n\r\n");
  if (response.rfind("HTTP/1.1 ", 0) != 0 || head_end == std::string::npos) return r;
  r.status = std::atoi(response.c_str() + 9);
  std::string head = response.substr(0, head_end);
  for (char& c : head) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  r.text = response.substr(head_end + 4);
  if (head.find("transfer-encoding: chunked") != std::string::npos) r.text = dechunk(r.text);
  r.body = json::parse(r.text, nullptr, false);
  return r;
}

/// Polls `probe` every 50 ms until it returns true or `timeout` passes.
bool eventually(std::chrono::milliseconds timeout, const std::function<bool()>& probe) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (probe()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return probe();
}

class EthercatServer : public ::testing::Test {
 protected:
  /// Further options for ecat-virtual-rig.
  virtual std::vector<std::string> rig_options() const { return {}; }

  fs::path tmp_;
  int port_ = -1;
  Child rig_, server_;

  void SetUp() override {
    const std::string why = test_support::enter_private_network_namespace();
    if (!why.empty()) BC_SKIP_OR_FAIL("no private network namespace available: " + why);
    const int rc = std::system("ip link set lo up && ip link add ecm type veth peer name ecs && "
                               "ip link set ecm up && ip link set ecs up");
    ASSERT_EQ(rc, 0) << "could not make the veth pair inside the namespace";
    tmp_ = fs::temp_directory_path() / ("ecat_server_" + std::to_string(::getpid()));
    fs::create_directories(tmp_);
    port_ = free_loopback_port();
    ASSERT_GT(port_, 0);
    ASSERT_TRUE(test_support::write_text_file((tmp_ / "server.json").string(),
                           json{{"bind", "127.0.0.1"},
                                {"port", port_},
                                {"control_lease_s", 120},
                                {"tokens", {{{"name", "op"}, {"role", "operator"}, {"token", kOperator}}}}}
                               .dump()));
    const std::string config = std::string(ECAT_REPO_ROOT) + "/config";
    std::vector<std::string> rig_argv{ECAT_RIG_BIN, "--interface", "ecs", "--config", config + "/ethercat.json",
                                      "--backend", "twin", "--rig-sim", config + "/rig-sim.json", "--fifo", "70",
                                      "--drive-fault-drive", "1"};
    for (const auto& option : rig_options()) rig_argv.push_back(option);
    rig_.spawn(rig_argv, tmp_ / "rig.json", tmp_ / "rig.err");
    ASSERT_GT(rig_.pid, 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the rig's socket is open
    server_.spawn({BC_SERVER_BIN, "--server-config", (tmp_ / "server.json").string(), "--config", config, "--port",
                   std::to_string(port_), "--db", (tmp_ / "bc.sqlite").string(), "--web",
                   std::string(ECAT_REPO_ROOT) + "/web", "--rig", "ethercat:ecm", "--rig-clock", "virtual"},
                  tmp_ / "server.out", tmp_ / "server.err");
    ASSERT_GT(server_.pid, 0);
    const bool healthy = eventually(std::chrono::seconds(30), [&] {
      return server_.running() && http(port_, "GET", "/api/health", nullptr, "").status == 200;
    });
    ASSERT_TRUE(healthy) << logs();
  }

  void TearDown() override {
    if (tmp_.empty()) return;
    server_.stop();
    rig_.stop();
    if (!HasFailure()) fs::remove_all(tmp_);
    else std::printf("logs kept in %s\n", tmp_.c_str());
  }

  std::string logs() const {
    return "\n--- server stderr:\n" + test_support::read_text_file(tmp_ / "server.err") + "\n--- rig stderr:\n" + test_support::read_text_file(tmp_ / "rig.err");
  }

  json state() { return http(port_, "GET", "/api/rig/state").body; }

  bool wait_for_state(const std::string& wanted, std::chrono::milliseconds timeout) {
    return eventually(timeout, [&] { return state().value("state", "") == wanted; });
  }

  /// POST /api/rig/reset, then waits until the server has also processed the loop's "landed" event
  /// (its telemetry pump closes the open recording on it; a lift-up sent before that would have its
  /// new recording closed by the old event).
  bool reset_to_landed() {
    const Reply r = http(port_, "POST", "/api/rig/reset", json::object());
    EXPECT_EQ(r.status, 200) << r.text;
    if (r.status != 200) return false;
    const std::uint64_t cycle = r.body["cycle"].get<std::uint64_t>();
    return eventually(std::chrono::seconds(10), [&] {
      const json events = http(port_, "GET", "/api/events?page_size=50").body;
      if (!events.contains("events")) return false;
      for (const auto& e : events["events"])
        if (e["kind"] == "state_change" && e["details"].value("state", "") == "landed" &&
            e["details"].value("cycle", std::uint64_t{0}) >= cycle)
          return true;
      return false;
    });
  }

  // A lift-up that a real-time miss of this shared machine (not the code under test) trips is
  // retried, at most kAttempts times in all, each trip printed with its cause and the bus counters;
  // the test needs one clean lift-up each time.
  static constexpr int kAttempts = 5;

  /// Lift-up with `gain_set_id` until levitating; the run id, or -1.
  std::int64_t lift_to_levitating(std::int64_t gain_set_id) {
    for (int attempt = 1; attempt <= kAttempts; ++attempt) {
      if (state().value("state", "") == "tripped") reset_to_landed();
      // A tripped run is closed by the server's telemetry pump shortly after the trip.
      Reply lift;
      eventually(std::chrono::seconds(5), [&] {
        lift = http(port_, "POST", "/api/rig/liftup", {{"gainset_id", gain_set_id}, {"profile", "ramp"}, {"ramp_s", 0.2}});
        return lift.status != 409 || lift.text.find("still recording") == std::string::npos;
      });
      EXPECT_EQ(lift.status, 202) << lift.text;
      if (lift.status != 202) return -1;
      std::string reached;
      eventually(std::chrono::seconds(10), [&] {
        reached = state().value("state", "");
        return reached == "levitating" || reached == "tripped";
      });
      if (reached == "levitating") return lift.body["run_id"].get<std::int64_t>();
      const json s = state();
      std::printf("lift-up attempt %d did not levitate: state %s, last trip %s, bus %s\n", attempt, reached.c_str(),
                  s["last_trip"].dump().c_str(), s["ethercat"]["faults"].dump().c_str());
    }
    ADD_FAILURE() << "no lift-up reached levitation in " << kAttempts << " attempts" << logs();
    return -1;
  }

  /// Lift-up, levitate 1.2 s, land; returns the closed run (with the lift-up metrics).
  json lift_levitate_land(std::int64_t gain_set_id) {
    for (int attempt = 1; attempt <= kAttempts; ++attempt) {
      const double lifted_at_s = state().value("time_s", 0.0);
      const std::int64_t run_id = lift_to_levitating(gain_set_id);
      if (run_id < 0) return nullptr;
      // 1.2 s of the loop's time (lockstep runs slower than the wall clock on a loaded machine):
      // the run's metrics window is the first 0.8 s after the lift command, all before the landing.
      eventually(std::chrono::seconds(30), [&] {
        const json s = state();
        return s.value("state", "") != "levitating" || s.value("time_s", 0.0) > lifted_at_s + 1.2;
      });
      const json s = state();
      if (s.value("state", "") != "levitating") {
        std::printf("levitation %d ended: state %s, last trip %s, bus %s\n", attempt, s.value("state", "").c_str(),
                    s["last_trip"].dump().c_str(), s["ethercat"]["faults"].dump().c_str());
        continue;
      }
      EXPECT_EQ(http(port_, "POST", "/api/rig/land", json::object()).status, 202);
      EXPECT_TRUE(wait_for_state("landed", std::chrono::seconds(10))) << state().dump(1);
      json run;
      eventually(std::chrono::seconds(10), [&] {
        run = http(port_, "GET", "/api/runs/" + std::to_string(run_id)).body;
        return run.value("status", "running") != "running";
      });
      return run;
    }
    ADD_FAILURE() << "no levitation lasted 1.2 s in " << kAttempts << " attempts" << logs();
    return nullptr;
  }

  static void expect_levitated_on_gravity_current(const json& run) {
    ASSERT_TRUE(run.is_object()) << run.dump();
    EXPECT_EQ(run.value("status", ""), "completed") << run.dump(1);
    const json& ends = run["metrics"]["liftup"]["ends"];
    ASSERT_EQ(ends.size(), 2u) << run.dump(1);
    for (int e = 0; e < 2; ++e) {
      const double error_m = ends[e]["final_error_m"].get<double>();
      const double rms_a = ends[e]["steady_rms_current_a"].get<double>();
      std::printf("end %s: final error %.2f um, steady rms current %.3f A, overshoot %.1f um\n", e ? "ND" : "D",
                  error_m * 1e6, rms_a, ends[e]["overshoot_m"].get<double>() * 1e6);
      EXPECT_LT(error_m, 5e-6) << "end " << e;
      EXPECT_NEAR(rms_a, 1.97, 0.15) << "end " << e << ": the gravity current per end";
    }
  }
};

TEST_F(EthercatServer, LiftUpOverRealFramesRideARigStallTripOnADriveFaultRecoverAndLiftAgain) {
  // The segment as the server reports it.
  json s = state();
  ASSERT_EQ(s.value("rig", ""), "ethercat:ecm") << s.dump(1) << logs();
  const json& ecat = s["ethercat"];
  EXPECT_EQ(ecat["slaves_found"], 6);
  EXPECT_EQ(ecat["slaves"].size(), 6u);
  EXPECT_TRUE(ecat["link_up"].get<bool>());
  EXPECT_GT(ecat["seconds_to_op"].get<double>(), 0.0);
  EXPECT_EQ(ecat["expected_lrw_wkc"], 16);
  EXPECT_TRUE(eventually(std::chrono::seconds(5), [&] { return state()["ethercat"].value("all_op", false); }))
      << state().dump(1);
  EXPECT_EQ(s.value("state", ""), "landed");

  // Step III as the commissioning script does it: LQR, observer 4x.
  ASSERT_EQ(http(port_, "POST", "/api/control/take", json::object()).status, 200);
  const Reply design = http(port_, "POST", "/api/designs",
                            {{"method", "lqr"}, {"m_n", 25e-6}, {"u_max_a", 2.0}, {"integral_weight", 1e6},
                             {"observer_factor", 4.0}});
  ASSERT_EQ(design.status, 201) << design.text;
  const std::int64_t gain_set_id = design.body["id"].get<std::int64_t>();
  ASSERT_EQ(http(port_, "POST", "/api/gainsets/" + std::to_string(gain_set_id) + "/activate", json::object()).status,
            200);

  // Step V over EtherCAT.
  expect_levitated_on_gravity_current(lift_levitate_land(gain_set_id));
  if (HasFailure()) return;

  // Fault while levitated: the rig process stalls for 0.3 s (no replies; its SM watchdog, on the wall
  // clock in this mode, expires). The rig's twin stood still with it, so the loop rides the lost
  // frames through on its model, and the slaves' return to OP (their drives briefly disabled by the
  // watchdog) on the bus's own recovery and the CiA 402 handshake: no trip (docs/faults.md).
  ASSERT_GT(lift_to_levitating(gain_set_id), 0);
  const json before = state();
  ::kill(rig_.pid, SIGSTOP);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(rig_.pid, SIGCONT);
  // Back to OP by itself (acknowledge, PRE-OP, SAFE-OP, OP inside the cyclic frame).
  EXPECT_TRUE(eventually(std::chrono::seconds(5), [&] {
    const json e = state()["ethercat"];
    return e["faults"]["recoveries_to_op"].get<std::uint64_t>() >
               before["ethercat"]["faults"]["recoveries_to_op"].get<std::uint64_t>() &&
           e.value("all_op", false);
  })) << state().dump(1);
  s = state();
  const json& after = s["ethercat"];
  std::printf("faults before the stall: %s\nafter: %s\n", before["ethercat"]["faults"].dump().c_str(),
              after["faults"].dump().c_str());
  EXPECT_EQ(s.value("state", ""), "levitating") << s.dump(1);
  EXPECT_EQ(s["counters"]["trips"], before["counters"]["trips"]) << s["last_trip"].dump();
  // Lockstep (--rig-clock virtual): each cycle waits up to frame_timeout_us (10 ms) for its reply,
  // so a 0.3 s stall loses about 30 frames.
  EXPECT_GE(after["faults"]["frames_lost"].get<std::uint64_t>(),
            before["ethercat"]["faults"]["frames_lost"].get<std::uint64_t>() + 10);
  EXPECT_GT(after["faults"]["slave_not_op"].get<std::uint64_t>(),
            before["ethercat"]["faults"]["slave_not_op"].get<std::uint64_t>());
  bool watchdog_code = false;
  for (const auto& slave : after["slaves"]) watchdog_code = watchdog_code || slave["last_al_status_code"] == 0x001B;
  EXPECT_TRUE(watchdog_code) << "a slave reported its SM watchdog (AL status code 0x001B)";

  // A drive's fault word while levitated: the levitation_d drive (SIGUSR1 to the rig) reports FAULT.
  const std::uint64_t drive_faults_before = state()["ethercat"]["faults"]["drive_faults"].get<std::uint64_t>();
  ::kill(rig_.pid, SIGUSR1);
  ASSERT_TRUE(wait_for_state("tripped", std::chrono::seconds(5))) << state().dump(1);
  s = state();
  EXPECT_EQ(s["last_trip"].value("cause", ""), "drive_fault") << s.dump(1);
  EXPECT_EQ(s["ethercat"]["faults"]["drive_faults"].get<std::uint64_t>(), drive_faults_before + 1);
  // Reset also resets the faulted drive (CiA 402 fault reset through the bus); lift again.
  ASSERT_TRUE(reset_to_landed()) << state().dump(1);
  expect_levitated_on_gravity_current(lift_levitate_land(gain_set_id));

  // The master's own link down: reported in the state and counted.
  const std::uint64_t link_down_before = state()["ethercat"]["faults"]["link_down"].get<std::uint64_t>();
  ASSERT_EQ(std::system("ip link set ecm down"), 0);
  EXPECT_TRUE(eventually(std::chrono::seconds(3), [&] {
    const json e = state()["ethercat"];
    return !e.value("link_up", true) && e["faults"]["link_down"].get<std::uint64_t>() > link_down_before;
  })) << state().dump(1);
  ASSERT_EQ(std::system("ip link set ecm up"), 0);
  EXPECT_TRUE(eventually(std::chrono::seconds(5), [&] {
    const json e = state()["ethercat"];
    return e.value("link_up", false) && e.value("all_op", false);
  })) << state().dump(1);

  EXPECT_EQ(server_.stop(), 0) << "SIGTERM: clean exit";
  EXPECT_EQ(rig_.stop(), 0);
  const json rig_summary = json::parse(test_support::read_text_file(tmp_ / "rig.json"), nullptr, false);
  ASSERT_TRUE(rig_summary.is_object()) << test_support::read_text_file(tmp_ / "rig.json");
  EXPECT_EQ(rig_summary["frames_rejected"], 0);
  std::printf("rig: %s\n", rig_summary.dump().c_str());
}

// The rig in lockstep with the server's loop (--rig-clock virtual with ecat-virtual-rig --lockstep):
// both agree on time, so stopping the server pauses the experiment instead of tripping it (the
// rig's SM watchdog counts frames, not wall time, while the link is up), and a link outage passes at
// the cycle rate instead of racing the loop's virtual clock ahead.
class EthercatServerLockstep : public EthercatServer {
 protected:
  std::vector<std::string> rig_options() const override { return {"--lockstep"}; }
};

TEST_F(EthercatServerLockstep, StoppingTheServerPausesTheExperimentAndALinkOutageIsPaced) {
  ASSERT_EQ(http(port_, "POST", "/api/control/take", json::object()).status, 200);
  const Reply design = http(port_, "POST", "/api/designs",
                            {{"method", "lqr"}, {"m_n", 25e-6}, {"u_max_a", 2.0}, {"integral_weight", 1e6}});
  ASSERT_EQ(design.status, 201) << design.text;
  const std::int64_t gain_set_id = design.body["id"].get<std::int64_t>();
  ASSERT_EQ(http(port_, "POST", "/api/gainsets/" + std::to_string(gain_set_id) + "/activate", json::object()).status,
            200);
  ASSERT_GT(lift_to_levitating(gain_set_id), 0);

  // SIGSTOP / SIGCONT of the server for 0.15 s, five times while levitated: no trip, no frame lost.
  for (int pause = 1; pause <= 5; ++pause) {
    const json before = state();
    ::kill(server_.pid, SIGSTOP);
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    ::kill(server_.pid, SIGCONT);
    const double resumed_at_s = before.value("time_s", 0.0);
    ASSERT_TRUE(eventually(std::chrono::seconds(10), [&] { return state().value("time_s", 0.0) > resumed_at_s + 0.3; }));
    const json after = state();
    EXPECT_EQ(after.value("state", ""), "levitating") << "pause " << pause << ": " << after.dump(1);
    EXPECT_EQ(after["counters"]["trips"], before["counters"]["trips"]) << after["last_trip"].dump();
    EXPECT_EQ(after["counters"]["touchdowns"], before["counters"]["touchdowns"]);
    EXPECT_EQ(after["ethercat"]["faults"]["frames_lost"], before["ethercat"]["faults"]["frames_lost"]);
    EXPECT_EQ(after["ethercat"]["faults"]["slave_not_op"], before["ethercat"]["faults"]["slave_not_op"]);
  }

  // Link outage of 0.5 s: the loop's clock advances at the cycle rate, not faster.
  const json before = state();
  const auto down_at = std::chrono::steady_clock::now();
  ASSERT_EQ(std::system("ip link set ecm down"), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const json during = state();
  ASSERT_EQ(std::system("ip link set ecm up"), 0);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - down_at).count();
  const double loop_s = during.value("time_s", 0.0) - before.value("time_s", 0.0);
  std::printf("link outage: %.3f s of loop time in %.3f s of wall time, dropped telemetry %s -> %s\n", loop_s, wall_s,
              before["counters"]["dropped_telemetry"].dump().c_str(), during["counters"]["dropped_telemetry"].dump().c_str());
  EXPECT_LE(loop_s, 1.05 * wall_s) << "the loop raced ahead of the wall clock while the link was down";
  // The loop runs on through the outage (paced, not frozen). How close it keeps to the cycle rate
  // is the host's scheduling: at load 8 it kept 0.28 s of 0.76 s, so only "it ran" is asserted
  // (100 cycles); the racing-ahead bound above is the claim.
  EXPECT_GE(loop_s, 100 * 50e-6) << "the loop stopped while the link was down";
  EXPECT_EQ(during["counters"]["dropped_telemetry"], before["counters"]["dropped_telemetry"]);
  EXPECT_EQ(during.value("state", ""), "tripped");
  EXPECT_EQ(during["last_trip"].value("cause", ""), "bus_fault");
  EXPECT_TRUE(eventually(std::chrono::seconds(5), [&] { return state()["ethercat"].value("all_op", false); }))
      << state().dump(1);
  ASSERT_TRUE(reset_to_landed()) << state().dump(1);
  ASSERT_GT(lift_to_levitating(gain_set_id), 0);
}

}  // namespace
