#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <new>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "rt/excite/stepped_sine.hpp"

#include "tests/support/allocation_counter.hpp"

using namespace rt::excite;

namespace {
constexpr double kTs = 50e-6;

SteppedSinePlan coarse_plan() {
  SteppedSinePlan p;
  p.inputs = {ExcitationInput::x_d, ExcitationInput::y_nd};
  p.f_min_hz = 20.0;
  p.f_max_hz = 700.0;
  p.points = 6;
  p.settle_min_s = 0.005;
  p.block_min_s = 0.005;
  return p;
}

/// Static plant with one sample of delay: y_c[n] = g_c·u_in[n−1]; gives |Y| = g·A.
struct StaticPlant {
  double gain_m_per_a = 20e-6;
  double last_u = 0.0;
  int input = 0;
};

void expect_throws_naming(const SteppedSinePlan& plan, const std::string& field) {
  try {
    (void)compile_plan(plan, kTs);
    FAIL() << "expected an error naming " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(SteppedSinePlan, CoherentGridHasWholePeriodsPerBlock) {
  SteppedSinePlan p;  // defaults: 1..750 Hz
  const SteppedSineSchedule s = compile_plan(p, kTs);
  ASSERT_EQ(s.point_count, 36);
  EXPECT_NEAR(s.points[0].frequency_hz, 1.0, 1e-9);
  EXPECT_NEAR(s.points[s.point_count - 1].frequency_hz, 750.0, 1e-9);
  for (int k = 0; k < s.point_count; ++k) {
    const PointTiming& t = s.points[k];
    EXPECT_NEAR(t.frequency_hz * t.samples_per_block * kTs, static_cast<double>(t.periods_per_block), 1e-9);
    EXPECT_GE(t.samples_per_block * kTs, p.block_min_s - 1e-12);
    if (k > 0) {
      EXPECT_GT(t.frequency_hz, s.points[k - 1].frequency_hz);
    }
  }
  // Requested log grid value vs coherent value: within 1/(2N).
  const double f5 = std::pow(750.0, 5.0 / 35.0);
  EXPECT_LE(std::abs(s.points[5].frequency_hz - f5) / f5, 0.5 / s.points[5].samples_per_block + 1e-12);
  EXPECT_GT(s.nominal_duration_s(), 100.0);  // four inputs, 1 Hz points take seconds
}

TEST(SteppedSinePlan, BadFieldsAreNamed) {
  SteppedSinePlan p = coarse_plan();
  p.f_max_hz = 6000.0;
  expect_throws_naming(p, "f_max_hz");
  p = coarse_plan();
  p.points = 0;
  expect_throws_naming(p, "points");
  p = coarse_plan();
  p.inputs = {ExcitationInput::x_d, ExcitationInput::x_d};
  expect_throws_naming(p, "inputs");
  p = coarse_plan();
  p.max_amplitude_a = 9.0;
  expect_throws_naming(p, "max_amplitude_a");
  p = coarse_plan();
  p.target_displacement_m = 50e-6;
  expect_throws_naming(p, "target_displacement_m");
  p = coarse_plan();
  p.blocks = 0;
  expect_throws_naming(p, "blocks");
  p = coarse_plan();
  p.extra_frequencies_hz = {-3.0};
  expect_throws_naming(p, "extra_frequencies_hz");
}

TEST(SteppedSine, AdaptsAmplitudeRampsAndPublishesEveryPointWithoutAllocating) {
  const SteppedSineSchedule s = compile_plan(coarse_plan(), kTs);
  auto gen = std::make_unique<SteppedSine>();
  ASSERT_TRUE(gen->load(s));
  gen->start();
  // Plant: 20 µm/A from the active input to every sensor channel; current demand otherwise 0.
  double last_u[5] = {0, 0, 0, 0, 0};
  double prev_d = 0.0, max_jump = 0.0;
  const test_support::AllocationCounter allocations;
  std::uint64_t n = 0;
  std::uint32_t published = 0;
  std::array<std::uint64_t, 12> published_at{};
  while (gen->status() != RunStatus::completed && n < 10'000'000) {
    CycleSignals sig;
    double u_active = last_u[0] + last_u[3];
    for (int c = 0; c < 4; ++c) sig.position_m[c] = 20e-6 * u_active;
    const double d = gen->step(sig);
    max_jump = std::max(max_jump, std::abs(d - prev_d));
    prev_d = d;
    for (int c = 0; c < 5; ++c) last_u[c] = sig.current_a[c];
    ++n;
    // the point published in this step carries this step's sample count as its end stamp
    if (gen->records_published() > published && published < published_at.size()) published_at[published++] = n;
  }
  EXPECT_EQ(allocations.count(), 0u);
  ASSERT_EQ(gen->status(), RunStatus::completed);
  EXPECT_EQ(gen->abort_reason(), AbortReason::none);
  ASSERT_EQ(gen->records_published(), 12u);
  // Target 4 µm at 20 µm/A → 0.2 A; the rule converges within the adaptation budget.
  for (std::uint32_t i = 0; i < gen->records_published(); ++i) {
    const PointRecord& r = gen->record(i);
    EXPECT_NEAR(r.amplitude_a, 0.2, 0.2 * 0.5) << i;
    const double y = std::abs(r.lock_in.mean[ch_x_d]);
    EXPECT_NEAR(y, 4e-6, 2e-6) << i;
    // y = g·u[n−1]: Y/U = g·e^{−jωT}
    const int in = static_cast<int>(r.input);
    const std::complex<double> g = r.lock_in.mean[ch_x_d] / r.lock_in.mean[ch_i_x_d + in];
    const std::complex<double> expect = 20e-6 * std::polar(1.0, -2.0 * std::numbers::pi * r.frequency_hz * kTs);
    EXPECT_LT(std::abs(g - expect) / 20e-6, 1e-9) << i;
    EXPECT_NEAR(r.lock_in.coherence[ch_x_d], 1.0, 1e-9);
  }
  for (std::uint32_t i = 0; i < 12; ++i) EXPECT_EQ(gen->record(i).end_sample, published_at[i]) << i;
  EXPECT_EQ(gen->record(0).input, ExcitationInput::x_d);
  EXPECT_EQ(gen->record(6).input, ExcitationInput::y_nd);
  // No jumps: the largest sample-to-sample change is what a sine of ≤ max amplitude at 700 Hz makes.
  EXPECT_LT(max_jump, 0.4 * 2.0 * std::numbers::pi * 700.0 * kTs * 1.05);
  // After finishing the excitation is zero.
  CycleSignals sig;
  EXPECT_EQ(gen->step(sig), 0.0);
}

TEST(SteppedSine, LeavingTheDisplacementEnvelopeAbortsCleanlyAndKeepsFinishedPoints) {
  SteppedSinePlan p = coarse_plan();
  p.displacement_limit_m = 20e-6;
  const SteppedSineSchedule s = compile_plan(p, kTs);
  auto gen = std::make_unique<SteppedSine>();
  ASSERT_TRUE(gen->load(s));
  gen->start();
  double last_u = 0.0, prev_d = 0.0, max_jump = 0.0;
  std::uint64_t n = 0, cycles_after_abort = 0;
  while ((gen->status() == RunStatus::running || n == 0) && n < 5'000'000) {
    CycleSignals sig;
    // After 1.5 s the rotor drifts off (1 µm per ms): eventually |y| exceeds 20 µm.
    const double t = static_cast<double>(n) * kTs;
    const double drift = t > 1.5 ? (t - 1.5) * 1e-3 : 0.0;
    sig.position_m[0] = 20e-6 * last_u + drift;
    const double d = gen->step(sig);
    max_jump = std::max(max_jump, std::abs(d - prev_d));
    prev_d = d;
    last_u = sig.current_a[0];
    if (gen->abort_reason() != AbortReason::none) ++cycles_after_abort;
    ++n;
  }
  ASSERT_EQ(gen->status(), RunStatus::aborted);
  EXPECT_EQ(gen->abort_reason(), AbortReason::displacement_envelope);
  EXPECT_GT(gen->records_published(), 0u);
  EXPECT_LT(gen->records_published(), 12u);
  EXPECT_EQ(cycles_after_abort, s.abort_ramp_samples + 1);  // detecting cycle + ramp over abort_ramp_s
  EXPECT_STREQ(gen->abort_snapshot().channel, "x_D");
  EXPECT_GT(gen->abort_snapshot().value, 20e-6);
  EXPECT_LT(max_jump, 0.1);
  CycleSignals sig;
  EXPECT_EQ(gen->step(sig), 0.0);
}

TEST(SteppedSine, RequestedAbortStopsAndLoadIsRefusedWhileRunning) {
  const SteppedSineSchedule s = compile_plan(coarse_plan(), kTs);
  auto gen = std::make_unique<SteppedSine>();
  ASSERT_TRUE(gen->load(s));
  gen->start();
  CycleSignals sig;
  for (int k = 0; k < 100; ++k) gen->step(sig);
  EXPECT_EQ(gen->status(), RunStatus::running);
  EXPECT_FALSE(gen->load(s));
  gen->request_abort();
  for (int k = 0; k < 1000; ++k) gen->step(sig);
  EXPECT_EQ(gen->status(), RunStatus::aborted);
  EXPECT_EQ(gen->abort_reason(), AbortReason::requested);
  EXPECT_TRUE(gen->load(s));
  EXPECT_EQ(gen->records_published(), 0u);
}

namespace {

/// A lightly damped mode seen in the current demands, as the 600 Hz bending mode is by the rigid
/// controller: i_y D = 2 A of levitation current + k·r, with r the excitation through a resonator
/// (unit DC gain, ζ 0.01 → about 50× at f0, k = 2). The sensors see the excitation flat (20 µm/A), so the
/// adaptation, which steers the displacement, has no reason to lower the amplitude before f0.
struct ResonantCurrentPlant {
  double f0_hz = 300.0, zeta = 0.01, k = 2.0;
  double r1 = 0.0, r2 = 0.0, last_d = 0.0;
  double a1 = 0.0, a2 = 0.0, b0 = 0.0;
  ResonantCurrentPlant() {
    const double w = 2.0 * std::numbers::pi * f0_hz * kTs;
    const double rho = std::exp(-zeta * 2.0 * std::numbers::pi * f0_hz * kTs);
    a1 = 2.0 * rho * std::cos(w * std::sqrt(1.0 - zeta * zeta));
    a2 = -rho * rho;
    b0 = 1.0 - a1 - a2;  // unit DC gain
  }
  void before(CycleSignals& sig) {
    const double r = a1 * r1 + a2 * r2 + b0 * last_d;
    r2 = r1;
    r1 = r;
    for (int c = 0; c < 4; ++c) sig.position_m[c] = 20e-6 * last_d;
    sig.current_a[1] = 2.0 + k * r;
  }
};

struct GuardRun {
  RunStatus status = RunStatus::idle;
  AbortReason reason = AbortReason::none;
  std::uint32_t records = 0;
  double max_current_a = 0.0;
  int backoffs_at_f0 = -1;
  double peak_current_at_f0_a = 0.0;
  std::size_t allocations = 0;
};

GuardRun run_with_resonance(double envelope_guard, std::unique_ptr<SteppedSine>& gen) {
  SteppedSinePlan p = coarse_plan();
  p.inputs = {ExcitationInput::x_d};
  p.f_min_hz = 100.0;
  p.f_max_hz = 600.0;
  p.points = 4;
  p.extra_frequencies_hz = {300.0};
  p.envelope_guard = envelope_guard;
  const SteppedSineSchedule s = compile_plan(p, kTs);
  EXPECT_TRUE(gen->load(s));
  gen->start();
  ResonantCurrentPlant plant;
  GuardRun out;
  const test_support::AllocationCounter allocations;
  for (std::uint64_t n = 0; n < 4'000'000 && (n == 0 || gen->status() == RunStatus::running); ++n) {
    CycleSignals sig;
    plant.before(sig);
    plant.last_d = gen->step(sig);
    out.max_current_a = std::max(out.max_current_a, std::abs(sig.current_a[1]));
  }
  out.allocations = allocations.count();
  out.status = gen->status();
  out.reason = gen->abort_reason();
  out.records = gen->records_published();
  for (std::uint32_t i = 0; i < out.records; ++i)
    if (std::abs(gen->record(i).frequency_hz - 300.0) < 1.0) {
      out.backoffs_at_f0 = gen->record(i).backoffs;
      out.peak_current_at_f0_a = gen->record(i).peak_current_a;
    }
  return out;
}

}  // namespace

TEST(SteppedSine, GuardBacksOffAtALightlyDampedModeWhereTheEnvelopeWouldAbort) {
  auto gen = std::make_unique<SteppedSine>();
  // Without the guard, the amplitude carried over from the point below f0 rings the mode past the
  // 8 A envelope: the run aborts (the case the guard exists for; a test that cannot fail otherwise).
  const GuardRun bare = run_with_resonance(1.0, gen);
  EXPECT_EQ(bare.status, RunStatus::aborted);
  EXPECT_EQ(bare.reason, AbortReason::current_envelope);
  EXPECT_EQ(bare.backoffs_at_f0, -1) << "the 300 Hz point never finished";
  const AbortSnapshot& at = gen->abort_snapshot();
  EXPECT_STREQ(at.channel, "i_y_D");
  EXPECT_GT(at.value, 8.0);
  EXPECT_DOUBLE_EQ(at.limit, 8.0);
  EXPECT_NEAR(at.frequency_hz, 300.0, 1.0);
  EXPECT_EQ(at.input, ExcitationInput::x_d);
  const std::string text = describe(at, AbortReason::current_envelope);
  EXPECT_NE(text.find("i_y_D"), std::string::npos) << text;
  EXPECT_NE(text.find("> 8 A at x_D 300."), std::string::npos) << text;

  const GuardRun guarded = run_with_resonance(0.8, gen);
  EXPECT_EQ(guarded.allocations, 0u);
  EXPECT_EQ(guarded.status, RunStatus::completed) << to_string(guarded.reason);
  EXPECT_EQ(guarded.records, 5u);
  EXPECT_GE(guarded.backoffs_at_f0, 1);
  EXPECT_LE(guarded.backoffs_at_f0, kMaxBackoffs);
  // The measurement after the back-off stays inside the guard band, and no cycle left the envelope.
  EXPECT_LE(guarded.peak_current_at_f0_a, 0.8 * 8.0);
  EXPECT_LE(guarded.max_current_a, 8.0);
  // The measurement is still right: Y/U = 20 µm/A·e^{−jωT} on the excited input.
  for (std::uint32_t i = 0; i < guarded.records; ++i) {
    const PointRecord& r = gen->record(i);
    const std::complex<double> g = r.lock_in.mean[ch_x_d] / r.lock_in.mean[ch_i_x_d];
    const std::complex<double> expect = 20e-6 * std::polar(1.0, -2.0 * std::numbers::pi * r.frequency_hz * kTs);
    EXPECT_LT(std::abs(g - expect) / 20e-6, 1e-6) << r.frequency_hz;
  }
}

TEST(SteppedSinePlan, EnvelopeGuardIsChecked) {
  SteppedSinePlan p = coarse_plan();
  p.envelope_guard = 0.05;
  expect_throws_naming(p, "envelope_guard");
  p.envelope_guard = 1.5;
  expect_throws_naming(p, "envelope_guard");
  p = coarse_plan();
  p.envelope_guard = 0.1;  // 6 µm target band against a 6 µm guard: the guard would fight the adaptation
  expect_throws_naming(p, "target_displacement_m");
}

