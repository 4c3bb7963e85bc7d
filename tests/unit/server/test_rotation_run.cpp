// Rotation runs (server/app/rotation_run.*): the tap that records `revolutions` turns,
// fed synthetic telemetry of a rotor at a known speed with a known 1× orbit, against a real store.
// Checks: the turn count and sample count of N requested turns (closed form 60·N/n·f_s), the 1×
// amplitude (x = A·cos θ gives |X₁| = A), turns counted across dropped samples, and a rotor that slows
// down ending the run `failed` at the recording timeout instead of recording for ever.
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "db/store.hpp"
#include "rt/control/rig_state.hpp"
#include "server/app/app_context.hpp"
#include "server/app/rotation_run.hpp"

namespace {

using server::app::RotationRunSpec;
using server::app::RotationRunTap;

constexpr double kSampleRateHz = 20000.0;
constexpr double kOrbitAmplitudeM = 2e-6;

class RotationRunTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = std::filesystem::temp_directory_path() / ("bc-rotation-unit-" + std::to_string(rd()));
    std::filesystem::create_directories(dir_);
    store_ = std::make_unique<db::Store>(dir_ / "bc.sqlite");
    ctx_.store = store_.get();
  }
  void TearDown() override {
    store_.reset();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  RotationRunSpec spec_for(double speed_rpm, int revolutions) {
    db::RunStart start;
    start.kind = "rotation";
    start.channels = server::app::rotation_channel_specs();
    start.sample_rate_hz = kSampleRateHz;
    const auto run = store_->begin_run(start);
    RotationRunSpec spec;
    spec.run_id = run.id;
    spec.run_started_ns = run.started_ns;
    spec.speed_rpm = speed_rpm;
    spec.revolutions = revolutions;
    spec.record_timeout_s = server::app::rotation_record_timeout_s(speed_rpm, revolutions);
    spec.sample_rate_hz = kSampleRateHz;
    return spec;
  }

  /// Feeds cycles 0.. of a rotor turning at `speed_rad_s(t)` until the tap has finished (or
  /// `max_s` of loop time); `keep(cycle)` false drops a cycle as a full telemetry ring would.
  template <class Speed, class Keep>
  void run_tap(RotationRunTap& tap, Speed speed_rad_s, Keep keep, double max_s) {
    const double dt = 1.0 / kSampleRateHz;
    double angle = 0.0;
    std::vector<rt::telemetry::Sample> batch;
    for (std::uint64_t cycle = 0; cycle * dt < max_s; ++cycle) {
      const double t = static_cast<double>(cycle) * dt;
      const double w = speed_rad_s(t);
      angle = std::fmod(angle + w * dt, 2.0 * std::numbers::pi);
      if (!keep(cycle)) continue;
      rt::telemetry::Sample s;
      s.time_s = t;
      s.cycle = cycle;
      s.state = static_cast<std::uint8_t>(rt::control::RigState::rotating);
      s.speed_rad_s = w;
      s.rotor_angle_rad = angle;
      s.position_m = {1e-6 + kOrbitAmplitudeM * std::cos(angle), kOrbitAmplitudeM * std::sin(angle), 0.0, 0.0};
      batch.push_back(s);
      if (batch.size() == 500) {
        if (!tap.on_samples(batch.data(), batch.size())) return;
        batch.clear();
      }
    }
    if (!batch.empty()) tap.on_samples(batch.data(), batch.size());
  }

  server::app::AppContext ctx_;
  std::filesystem::path dir_;
  std::unique_ptr<db::Store> store_;
};

constexpr double rad_s(double rpm) { return rpm * 2.0 * std::numbers::pi / 60.0; }

TEST(RotationRecordTime, ScalesWithTurnsOverSpeed) {
  EXPECT_DOUBLE_EQ(server::app::rotation_record_s(300.0, 5), 1.0);
  EXPECT_DOUBLE_EQ(server::app::rotation_record_s(150.0, 300), 120.0);  // the bound: 300 turns at 150 r/min
  EXPECT_DOUBLE_EQ(server::app::rotation_record_timeout_s(300.0, 5), 2.5);
  EXPECT_DOUBLE_EQ(server::app::rotation_record_timeout_s(60.0, 20), 31.0);
}

TEST_F(RotationRunTest, RecordsTheRequestedTurns) {
  auto spec = spec_for(300.0, 5);
  RotationRunTap tap(ctx_, spec);
  run_tap(tap, [](double) { return rad_s(300.0); }, [](std::uint64_t) { return true; }, 10.0);
  ASSERT_TRUE(tap.finished());
  const auto run = store_->get_run(spec.run_id);
  EXPECT_EQ(run.status, "completed") << run.status_detail;
  const auto& m = run.metrics;
  EXPECT_EQ(m["revolutions_requested"], 5);
  EXPECT_EQ(m["revolutions_recorded"], 5);
  EXPECT_NEAR(m["revolutions"].get<double>(), 5.0, 1e-3);
  // 5 turns at 300 r/min are 1 s: 20000 samples (+1, the sample that completes the last turn)
  EXPECT_NEAR(m["samples"].get<double>(), 20000.0, 2.0);
  EXPECT_EQ(m["cycles_missed"], 0);
  EXPECT_EQ(run.sample_count, m["samples"].get<std::int64_t>());
  // x = A·cos θ: X₁ = A (and y = A·sin θ: |Y₁| = A); ND end at rest: 0
  EXPECT_NEAR(m["sync_amplitude_m"]["D"].get<double>(), kOrbitAmplitudeM, 1e-3 * kOrbitAmplitudeM);
  EXPECT_NEAR(m["sync_amplitude_m"]["ND"].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(m["measured_speed_rpm"].get<double>(), 300.0, 1e-9);
}

TEST_F(RotationRunTest, CountsTurnsAcrossDroppedSamples) {
  auto spec = spec_for(300.0, 5);
  RotationRunTap tap(ctx_, spec);
  // after the 1 s settle keep 1000 cycles of every 8000: gaps of 7000 cycles are 0.35 s = 1.75
  // turns, which the wrapped angle alone would count as a quarter turn backwards. Recording starts
  // at the first kept cycle after settling, 24000 (t = 1.2 s); 5 turns later (t = 2.2 s) falls in a
  // gap, so the run ends at the next kept cycle, 48000 (t = 2.4 s), after exactly 6 turns.
  run_tap(tap, [](double) { return rad_s(300.0); },
          [](std::uint64_t c) { return c < 20000 || c % 8000 < 1000; }, 10.0);
  ASSERT_TRUE(tap.finished());
  const auto run = store_->get_run(spec.run_id);
  EXPECT_EQ(run.status, "completed") << run.status_detail;
  const auto& m = run.metrics;
  EXPECT_NEAR(m["revolutions"].get<double>(), 6.0, 1e-6);
  EXPECT_EQ(m["revolutions_recorded"], 6);
  // cycles 24000..48000: blocks at 24000, 32000, 40000 (1000 each) and 48000 kept, the rest missed
  EXPECT_EQ(m["samples"], 3001);
  EXPECT_EQ(m["cycles_missed"], 21000);
}

TEST_F(RotationRunTest, ASlowingRotorEndsAtTheRecordingTimeout) {
  auto spec = spec_for(300.0, 5);
  RotationRunTap tap(ctx_, spec);
  // settles at 300 r/min, then (1.5 s in, while recording) coasts at a tenth of the speed: the five
  // turns would take ~8 s more; the run must end failed after record_timeout_s = 2.5 s of recording
  run_tap(tap, [](double t) { return t < 1.5 ? rad_s(300.0) : rad_s(30.0); }, [](std::uint64_t) { return true; }, 30.0);
  ASSERT_TRUE(tap.finished());
  const auto run = store_->get_run(spec.run_id);
  EXPECT_EQ(run.status, "failed");
  EXPECT_NE(run.status_detail.find("of 5 turns within 2.5"), std::string::npos) << run.status_detail;
  const auto& m = run.metrics;
  EXPECT_LT(m["revolutions"].get<double>(), 5.0);
  EXPECT_EQ(m["revolutions_recorded"], static_cast<int>(std::floor(m["revolutions"].get<double>())));
  // recording started after the 1 s settle; the run ends at 2.5 s of recording
  EXPECT_NEAR(m["samples"].get<double>(), 2.5 * kSampleRateHz, 2.0);
}

}  // namespace
