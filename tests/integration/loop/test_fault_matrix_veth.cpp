// The fault matrix of docs/faults.md over real EtherCAT frames: this test process enters a network
// namespace of its own, makes a veth pair, starts ONE `ecat-virtual-rig --lockstep
// --commands-on-stdin` (six emulated slaves, the twin behind them) on one end and runs the realtime
// loop over the master (`EthercatRig`, CycleTiming::lockstep) on the other, cycled on this thread.
// Faults reach the rig as lines on its stdin (fault_commands.hpp); the link goes down by taking the
// master's interface down; a host stall is this thread sleeping between two cycles. Every row the
// twin-only harness cannot tell apart from a lockstep rig ("plant on its own time") is left to
// test_fault_matrix_twin.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <net/if.h>
#include <signal.h>
#include <spawn.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <memory>
#include <sstream>
#include <thread>

#include "config/loader/ethercat_config.hpp"
#include "rt/bus/ethercat/ethercat_rig.hpp"
#include "rt/loop/cycle_clock.hpp"
#include "tests/integration/loop/matrix_runner.hpp"
#include "tests/support/rig_fixture.hpp"
#include "tests/support/network_namespace.hpp"
#include "tests/support/skip_or_fail.hpp"

extern char** environ;

namespace {

using fault_matrix::Fault;
using fault_matrix::State;

const rt::model::MachineParameters kMachine{};
constexpr const char* kMaster = "ecm";
constexpr const char* kRigSide = "ecs";

bool set_link(const char* name, bool up) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return false;
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, name, IFNAMSIZ - 1);
  bool ok = ::ioctl(fd, SIOCGIFFLAGS, &ifr) == 0;
  if (ok) {
    if (up) ifr.ifr_flags = static_cast<short>(ifr.ifr_flags | IFF_UP);
    else ifr.ifr_flags = static_cast<short>(ifr.ifr_flags & ~IFF_UP);
    ok = ::ioctl(fd, SIOCSIFFLAGS, &ifr) == 0;
  }
  ::close(fd);
  return ok;
}

/// ecat-virtual-rig with a pipe on its stdin for fault commands.
struct RigProcess {
  pid_t pid = -1;
  int commands = -1;  // write end of the rig's stdin
  std::string err_file;
  bool spawn(const std::vector<std::string>& argv, const std::string& out_file, const std::string& err) {
    err_file = err;
    int fds[2];
    if (::pipe(fds) != 0) return false;
    posix_spawn_file_actions_t a;
    posix_spawn_file_actions_init(&a);
    posix_spawn_file_actions_adddup2(&a, fds[0], 0);
    posix_spawn_file_actions_addclose(&a, fds[1]);
    posix_spawn_file_actions_addopen(&a, 1, out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&a, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<char*> args;
    for (const auto& s : argv) args.push_back(const_cast<char*>(s.c_str()));
    args.push_back(nullptr);
    const int rc = posix_spawn(&pid, args[0], &a, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&a);
    ::close(fds[0]);
    commands = fds[1];
    return rc == 0;
  }
  void send(const std::string& line) {
    const std::string text = line + "\n";
    ASSERT_EQ(::write(commands, text.data(), text.size()), static_cast<ssize_t>(text.size()));
    // The rig's reader thread queues it; the rig applies it before the next frame, and in lockstep
    // no frame passes while this thread waits.
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ~RigProcess() {
    if (commands >= 0) ::close(commands);
    if (pid > 0) {
      ::kill(pid, SIGTERM);
      int status = 0;
      for (int k = 0; k < 200 && ::waitpid(pid, &status, WNOHANG) == 0; ++k)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      if (::waitpid(pid, &status, WNOHANG) == 0) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
      }
    }
  }
};

class VethHarness final : public fault_matrix::Harness {
 public:
  VethHarness(std::unique_ptr<rt::bus::ethercat::EthercatRig> rig, RigProcess& process)
      : rig_(std::move(rig)), process_(process), loop_(rt_test::loop_config(kMachine), rig_->cyclic_bus()),
        clock_(loop_.config().sample_time_s) {
    clock_.start();
    EXPECT_TRUE(loop_.load_initial_gains(rt_test::radial_gains(kMachine, rt::design::DesignMethod::lqr),
                                         rt_test::axial_gains(kMachine), 1)
                    .ok);
    for (std::size_t p = 0; p < rig_->config().slaves.size(); ++p)
      position_of_role_[static_cast<std::size_t>(rig_->config().slaves[p].role)] = p;
    cycle();  // the loop takes the bus over from the keep-alive thread before any fault is injected
  }
  bool has_deadlines() const override { return false; }
  rt::loop::RigLoop& loop() override { return loop_; }
  void cycle() override { loop_.cycle(clock_.wait_next()); }
  void inject(const Fault& f) override {
    using K = Fault::Kind;
    switch (f.kind) {
      case K::lost_frames: process_.send("drop-replies " + std::to_string(f.count)); break;
      case K::short_wkc: process_.send("short-wkc " + std::to_string(f.count)); break;
      case K::slave_leaves_op: process_.send("slave-error " + std::to_string(slave_position(f.drive))); break;
      case K::link_down: ASSERT_TRUE(set_link(kMaster, false)); break;
      case K::drive_fault: process_.send("drive-fault " + std::to_string(static_cast<int>(f.drive))); break;
      case K::overcurrent: process_.send("overcurrent " + std::to_string(static_cast<int>(f.drive))); break;
      case K::host_stall: stall(f); break;
    }
  }
  void end(const Fault& f) override {
    if (f.kind == Fault::Kind::link_down) {
      ASSERT_TRUE(set_link(kMaster, true));
    }
  }
  // The loop thread stops for the stall, as a paused process's would; the lockstep rig waits.
  void stall(const Fault& f) override {
    std::this_thread::sleep_for(std::chrono::microseconds(std::lround(f.seconds * 1e6)));
  }
  std::string describe() override {
    const auto s = rig_->bus().snapshot();
    std::ostringstream out;
    out << "bus: cycles " << s.cycles << ", lost " << s.frames_lost << ", wkc low " << s.working_counter_low
        << ", not OP " << s.slave_not_op << ", link down " << s.link_down << ", drive faults " << s.drive_faults
        << ", bus trips " << s.trips << ", recoveries " << s.recoveries << "; rig stderr: " << test_support::read_text_file(process_.err_file);
    return out.str();
  }
  rt::bus::ethercat::EthercatRig& rig() { return *rig_; }

 private:
  std::size_t slave_position(rt::bus::DriveIndex d) const {
    return position_of_role_[static_cast<std::size_t>(d) + 1];  // SlaveRole = DriveIndex + 1
  }
  std::unique_ptr<rt::bus::ethercat::EthercatRig> rig_;
  RigProcess& process_;
  rt::loop::RigLoop loop_;
  rt::loop::VirtualClock clock_;
  std::array<std::size_t, rt::bus::kDriveCount + 1> position_of_role_{};
};

/// One namespace, one rig process and one master for the whole binary.
class VethRig : public ::testing::Environment {
 public:
  void SetUp() override {
    skip_reason = test_support::enter_private_network_namespace();
    if (!skip_reason.empty()) return;
    const int rc = std::system("ip link set lo up && ip link add ecm type veth peer name ecs && "
                               "ip link set ecm up && ip link set ecs up");
    if (rc != 0) {
      setup_error = "could not make the veth pair inside the namespace";
      return;
    }
    tmp = "/tmp/fault_matrix_veth_" + std::to_string(::getpid());
    std::system(("mkdir -p " + tmp).c_str());
    const std::string config = std::string(BC_REPO_ROOT) + "/config";
    if (!process.spawn({ECAT_RIG_BIN, "--interface", kRigSide, "--config", config + "/ethercat.json", "--backend",
                        "twin", "--rig-sim", config + "/rig-sim.json", "--fifo", "70", "--lockstep", "--commands-on-stdin"},
                       tmp + "/rig.json", tmp + "/rig.err")) {
      setup_error = "could not start ecat-virtual-rig";
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the rig's socket is open
    try {
      auto rig = rt::bus::ethercat::EthercatRig::open(kMaster, cfg::load_ethercat_config(config + "/ethercat.json"), false,
                                                      rt::bus::ethercat::CycleTiming::lockstep);
      harness = std::make_unique<VethHarness>(std::move(rig), process);
    } catch (const std::exception& e) {
      setup_error = std::string("EtherCAT bring-up: ") + e.what() + "; rig: " + test_support::read_text_file(tmp + "/rig.err");
    }
  }
  void TearDown() override {
    harness.reset();
    if (!tmp.empty()) std::system(("rm -rf " + tmp).c_str());
  }
  std::string skip_reason, setup_error, tmp;
  RigProcess process;
  std::unique_ptr<VethHarness> harness;
};

VethRig* g_rig = nullptr;

void run_column(State s) {
  if (!g_rig->skip_reason.empty()) BC_SKIP_OR_FAIL("no private network namespace: " + g_rig->skip_reason);
  ASSERT_TRUE(g_rig->setup_error.empty()) << g_rig->setup_error;
  // The loop thread at SCHED_FIFO where permitted, as the server's (each lockstep cycle is one round
  // trip, and on a loaded machine a SCHED_OTHER thread waits for its time slice at every wake-up).
  rt::loop::apply_realtime_settings({.fifo_priority = 60, .cpu = -1, .lock_memory = false, .timer_slack_1ns = true});
  fault_matrix::MatrixRunner runner(*g_rig->harness);
  static const auto rows = fault_matrix::read_matrix(std::string(BC_REPO_ROOT) + "/docs/faults.md");
  for (const auto& row : rows) {
    if (row.fault.plant_on_own_time) continue;  // a lockstep rig waits for its master: twin-only rows
    runner.check(row, s);
    if (::testing::Test::HasFatalFailure()) return;
  }
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  g_rig = new VethRig;
  ::testing::AddGlobalTestEnvironment(g_rig);  // owned by gtest
  return RUN_ALL_TESTS();
}

TEST(VethFaultMatrix, Landed) { run_column(State::landed); }
TEST(VethFaultMatrix, Lifting) { run_column(State::lifting); }
TEST(VethFaultMatrix, Levitating) { run_column(State::levitating); }
TEST(VethFaultMatrix, Rotating) { run_column(State::rotating); }
TEST(VethFaultMatrix, Identifying) { run_column(State::identifying); }
