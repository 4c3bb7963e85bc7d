// Every cell of the fault matrix (docs/faults.md) on the digital twin, in virtual time: the realtime
// loop over SimBus, the rig's faults injected where the twin and SimBus model them. One test per
// rig state runs the whole column on one rig, recovering after each fault without a restart.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>

#include "config/loader/rig_sim_config.hpp"
#include "rt/bus/sim/sim_bus.hpp"
#include "rt/loop/cycle_clock.hpp"
#include "tests/integration/loop/matrix_runner.hpp"
#include "tests/support/rig_fixture.hpp"

namespace {

using fault_matrix::Fault;
using fault_matrix::State;

const rt::model::MachineParameters kMatrixMachine{};

/// The twin's truth the server runs (config/rig-sim.json): its drives' own overcurrent protection
/// (20 A) sits above the loop's 12 A threshold, as on the real drives.
rt::twin::RigSimParameters twin_parameters() {
  static const rt::twin::RigSimParameters p = cfg::load_rig_sim_config(std::string(BC_REPO_ROOT) + "/config/rig-sim.json");
  return p;
}

/// The twin behind SimBus. `plant_on_own_time`: the twin follows the loop's elapsed time
/// (StepMode::on_advance, what hardware does) instead of one cycle per exchange.
class TwinHarness final : public fault_matrix::Harness {
 public:
  explicit TwinHarness(bool plant_on_own_time)
      : bus_(twin_parameters(), plant_on_own_time ? rt::bus::sim::StepMode::on_advance
                                                  : rt::bus::sim::StepMode::on_exchange),
        loop_(rt_test::loop_config(kMatrixMachine), bus_),
        clock_(loop_.config().sample_time_s) {
    clock_.start();
    const auto check = loop_.load_initial_gains(rt_test::radial_gains(kMatrixMachine, rt::design::DesignMethod::lqr),
                                                rt_test::axial_gains(kMatrixMachine), 1);
    EXPECT_TRUE(check.ok);
  }
  rt::loop::RigLoop& loop() override { return loop_; }
  void cycle() override {
    rt::loop::CycleTiming t = clock_.wait_next();
    if (stall_cycles_ > 0) {  // the deadlines the host stall made the loop miss
      t.overruns = stall_cycles_;
      stall_cycles_ = 0;
    }
    loop_.cycle(t);
  }
  void inject(const Fault& f) override {
    using K = Fault::Kind;
    switch (f.kind) {
      case K::lost_frames: bus_.drop_frames(f.count); break;
      case K::short_wkc: bus_.short_working_counter(f.count); break;
      // As the EtherCAT segment: the slave is out of OP until the master's recovery brings it
      // back (5 cycles from an AL error, rt/bus/ethercat), the drive getting the safe outputs.
      case K::slave_leaves_op: bus_.slave_out_of_op(f.drive, 5); break;
      case K::link_down: bus_.set_link_down(true); break;
      case K::drive_fault: bus_.inject_drive_fault(f.drive, 0x2310); break;
      case K::overcurrent: bus_.inject_overcurrent(f.drive); break;
      case K::host_stall: stall(f); break;
    }
  }
  void end(const Fault& f) override {
    if (f.kind == Fault::Kind::link_down) bus_.set_link_down(false);
  }
  void stall(const Fault& f) override { stall_cycles_ = static_cast<std::uint32_t>(std::lround(f.seconds / 50e-6)); }
  std::string describe() override { return "twin, frames lost " + std::to_string(bus_.frames_lost()); }

 private:
  rt::bus::sim::SimBus bus_;
  rt::loop::RigLoop loop_;
  rt::loop::VirtualClock clock_;
  std::uint32_t stall_cycles_ = 0;
};

std::vector<fault_matrix::Row> matrix() {
  static const auto rows = fault_matrix::read_matrix(std::string(BC_REPO_ROOT) + "/docs/faults.md");
  return rows;
}

void run_column(State s) {
  TwinHarness twin(false), own_time(true);
  fault_matrix::MatrixRunner on_twin(twin), on_own_time(own_time);
  for (const auto& row : matrix()) {
    fault_matrix::MatrixRunner& runner = row.fault.plant_on_own_time ? on_own_time : on_twin;
    runner.check(row, s);
    if (::testing::Test::HasFatalFailure()) return;
  }
}

}  // namespace

TEST(TwinFaultMatrix, DocumentHasEveryFaultOfTheIssueInEveryState) {
  const auto rows = matrix();
  auto has = [&](Fault::Kind kind, auto pred) {
    for (const auto& r : rows)
      if (r.fault.kind == kind && pred(r.fault)) return true;
    return false;
  };
  for (int n : {1, 3, 20}) EXPECT_TRUE(has(Fault::Kind::lost_frames, [n](const Fault& f) { return f.count == n; })) << n;
  EXPECT_TRUE(has(Fault::Kind::short_wkc, [](const Fault&) { return true; }));
  EXPECT_TRUE(has(Fault::Kind::slave_leaves_op, [](const Fault&) { return true; }));
  for (double t : {0.1, 2.0}) EXPECT_TRUE(has(Fault::Kind::link_down, [t](const Fault& f) { return f.seconds == t; })) << t;
  for (std::size_t d = 0; d < rt::bus::kDriveCount; ++d)
    EXPECT_TRUE(has(Fault::Kind::drive_fault, [d](const Fault& f) { return static_cast<std::size_t>(f.drive) == d; }))
        << rt::bus::to_string(static_cast<rt::bus::DriveIndex>(d));
  EXPECT_TRUE(has(Fault::Kind::overcurrent, [](const Fault&) { return true; }));
  for (double t : {0.02, 0.15})
    EXPECT_TRUE(has(Fault::Kind::host_stall, [t](const Fault& f) { return std::abs(f.seconds - t) < 1e-9; })) << t;
  // The server process's faults: their rows are checked by server_sigkill_recording and
  // server_storage_full, which read them from the same table.
  std::vector<fault_matrix::ProcessRow> process_rows;
  fault_matrix::read_matrix(std::string(BC_REPO_ROOT) + "/docs/faults.md", &process_rows);
  for (const char* name : fault_matrix::kProcessFaults) {
    EXPECT_EQ(std::count_if(process_rows.begin(), process_rows.end(),
                            [name](const fault_matrix::ProcessRow& r) { return r.name == name; }),
              1)
        << name;
  }
}

TEST(TwinFaultMatrix, Landed) { run_column(State::landed); }
TEST(TwinFaultMatrix, Lifting) { run_column(State::lifting); }
TEST(TwinFaultMatrix, Levitating) { run_column(State::levitating); }
TEST(TwinFaultMatrix, Rotating) { run_column(State::rotating); }
TEST(TwinFaultMatrix, Identifying) { run_column(State::identifying); }
