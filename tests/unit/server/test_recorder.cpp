// The lift-up recorder (server/app/recorder.*, run_recording.*) against a real store, fed telemetry
// the way the pump hands it over (samples in cycle order, each event after the samples of the
// cycles up to its own), with the pump far behind the loop as on the virtual clock. Checks, from the
// stored samples' `cycle` channel: a run starts at the cycle after its lift command and ends at its
// end event's cycle whatever the backlog held before and after; a refused lift stores nothing; a run
// whose end is still in the backlog when the next lift begins keeps its own cycles.
#include <filesystem>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "db/store.hpp"
#include "rt/control/rig_state.hpp"
#include "server/app/app_context.hpp"
#include "server/app/recorder.hpp"

namespace {

using rt::control::RigState;
using server::app::Recorder;

constexpr double kPeriodS = 50e-6;

class RecorderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = std::filesystem::temp_directory_path() / ("bc-recorder-unit-" + std::to_string(rd()));
    std::filesystem::create_directories(dir_);
    store_ = std::make_unique<db::Store>(dir_ / "bc.sqlite");
    ctx_.store = store_.get();
    recorder_ = std::make_unique<Recorder>(ctx_);
  }
  void TearDown() override {
    recorder_.reset();
    store_.reset();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  /// Samples of cycles [from, to] in `state`, handed over as the pump would.
  void feed(std::uint64_t from, std::uint64_t to, RigState state) {
    std::vector<rt::telemetry::Sample> batch;
    for (std::uint64_t c = from; c <= to; ++c) {
      rt::telemetry::Sample s;
      s.cycle = c;
      s.time_s = static_cast<double>(c) * kPeriodS;
      s.state = static_cast<std::uint8_t>(state);
      batch.push_back(s);
    }
    recorder_->add(batch.data(), batch.size());
  }
  void event(rt::loop::EventKind kind, std::uint64_t cycle, RigState state, RigState previous) {
    rt::loop::Event e;
    e.kind = kind;
    e.cycle = cycle;
    e.time_s = static_cast<double>(cycle) * kPeriodS;
    e.state = state;
    e.previous = previous;
    e.cause = kind == rt::loop::EventKind::trip ? rt::control::TripCause::commanded : rt::control::TripCause::none;
    recorder_->on_event(e);
  }
  std::int64_t begin(std::uint64_t command_cycle) {
    db::RunStart start;
    start.kind = "liftup";
    start.software_version = "test";
    return recorder_->begin(start, command_cycle);
  }
  /// The stored `cycle` channel of a run (exact below 2^24).
  std::vector<float> stored_cycles(std::int64_t run_id) {
    store_->flush();
    db::SampleQuery q;
    q.channels = {"cycle"};
    q.max_points = db::kMaxPoints;
    const auto s = store_->read_samples(run_id, q);
    return s.values.empty() ? std::vector<float>{} : s.values[0];
  }

  std::filesystem::path dir_;
  std::unique_ptr<db::Store> store_;
  server::app::AppContext ctx_;
  std::unique_ptr<Recorder> recorder_;
};

TEST_F(RecorderTest, ARunStartsAfterItsCommandAndEndsAtItsTripWhateverTheBacklogHolds) {
  feed(0, 99, RigState::landed);
  recorder_->arm(100);              // the lift is about to be sent
  feed(100, 4999, RigState::landed);  // the pump drains the backlog while the loop answers
  const auto run = begin(5104);     // applied at the end of cycle 5104
  feed(5000, 5104, RigState::landed);
  feed(5105, 9000, RigState::lifting);
  event(rt::loop::EventKind::state_changed, 9000, RigState::levitating, RigState::lifting);
  feed(9001, 12000, RigState::levitating);
  event(rt::loop::EventKind::trip, 12000, RigState::tripped, RigState::levitating);
  feed(12001, 15000, RigState::tripped);
  const auto cycles = stored_cycles(run);
  ASSERT_EQ(cycles.size(), 12000u - 5105u + 1u);
  EXPECT_EQ(cycles.front(), 5105.f);
  EXPECT_EQ(cycles.back(), 12000.f);
  const auto r = store_->get_run(run);
  EXPECT_EQ(r.status, "failed");
  EXPECT_EQ(r.status_detail, "trip: commanded");
  EXPECT_EQ(r.metrics["first_cycle"], 5105);
  EXPECT_EQ(r.metrics["command_cycle"], 5104);
  EXPECT_NEAR(r.metrics["levitating_after_s"].get<double>(), (9000 - 5105) * kPeriodS, 1e-12);
  EXPECT_FALSE(recorder_->recording_run_id());
}

TEST_F(RecorderTest, ARefusedLiftStoresNothingAndTheRunningRecordingKeepsItsSamples) {
  recorder_->arm(10);
  const auto a = begin(10);
  feed(0, 5000, RigState::lifting);
  recorder_->arm(5001);             // a second lift-up, which the loop refuses (already up)
  feed(5001, 6000, RigState::levitating);
  recorder_->disarm();
  feed(6001, 7000, RigState::levitating);
  event(rt::loop::EventKind::state_changed, 7000, RigState::landed, RigState::landing);
  feed(7001, 7100, RigState::landed);
  EXPECT_EQ(store_->list_runs({}).runs.size(), 1u) << "the refused lift stored a run";
  const auto cycles = stored_cycles(a);
  ASSERT_EQ(cycles.size(), 7000u - 11u + 1u);
  EXPECT_EQ(cycles.front(), 11.f);
  EXPECT_EQ(cycles.back(), 7000.f);
  EXPECT_EQ(store_->get_run(a).status, "completed");
}

TEST_F(RecorderTest, ARunWhoseEndIsStillInTheBacklogKeepsItsCyclesBesideTheNextOne) {
  recorder_->arm(1400);
  const auto a = begin(1499);
  feed(1400, 1900, RigState::lifting);
  // The loop has tripped (2000), been reset (landed 2050) and lifted again (command at 2199)
  // before the pump has handed over anything after 1900.
  recorder_->arm(2190);
  const auto b = begin(2199);
  EXPECT_EQ(recorder_->recording_run_id(), b);
  feed(1901, 2000, RigState::levitating);
  event(rt::loop::EventKind::trip, 2000, RigState::tripped, RigState::levitating);
  feed(2001, 2049, RigState::tripped);
  event(rt::loop::EventKind::state_changed, 2050, RigState::landed, RigState::tripped);
  feed(2050, 2199, RigState::landed);
  feed(2200, 2600, RigState::lifting);
  event(rt::loop::EventKind::state_changed, 2600, RigState::landed, RigState::landing);
  feed(2601, 2700, RigState::landed);
  const auto ca = stored_cycles(a);
  ASSERT_FALSE(ca.empty());
  EXPECT_EQ(ca.front(), 1500.f);
  EXPECT_EQ(ca.back(), 2000.f);
  EXPECT_EQ(ca.size(), 501u);
  EXPECT_EQ(store_->get_run(a).status, "failed");
  const auto cb = stored_cycles(b);
  ASSERT_FALSE(cb.empty());
  EXPECT_EQ(cb.front(), 2200.f);
  EXPECT_EQ(cb.back(), 2600.f);
  EXPECT_EQ(store_->get_run(b).status, "completed");
}

TEST_F(RecorderTest, ShutdownClosesEveryOpenRunWithTheGivenStatus) {
  recorder_->arm(0);
  const auto a = begin(0);
  feed(0, 3000, RigState::levitating);
  recorder_->finish_all("aborted", "server shutdown");
  const auto r = store_->get_run(a);
  EXPECT_EQ(r.status, "aborted");
  EXPECT_EQ(r.status_detail, "server shutdown");
  EXPECT_EQ(stored_cycles(a).size(), 3000u);
}

}  // namespace
