// The orthogonal multisine against closed forms: a static 4×4 plant with one sample of delay under a
// static feedback, so G(e^{jωT}) = G0·e^{−jωT} and S_i = (I + K0·G0·e^{−jωT})⁻¹ exactly; white
// sensor noise of known σ for the period-to-period variance; quadratic and cubic plants for the
// nonlinear distortion lines.
#include <cmath>
#include <complex>
#include <functional>
#include <memory>
#include <numbers>
#include <random>
#include <string>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "rt/excite/multisine.hpp"
#include "rt/excite/multisine_analysis.hpp"
#include "rt/excite/multisine_plan.hpp"
#include "rt/excite/multisine_tables.hpp"
#include "tests/support/allocation_counter.hpp"

using namespace rt::excite;

namespace {
constexpr double kCycleS = 50e-6;   // (unity builds merge the test files: names of their own)
using Matrix4cd = Eigen::Matrix<std::complex<double>, 4, 4>;

MultisinePlan short_plan() {
  MultisinePlan p;
  p.f_min_hz = 20.0;
  p.f_max_hz = 2000.0;
  p.points = 12;
  p.period_s = 0.05;   // N = 1000, lines on odd multiples of 20 Hz
  p.settle_s = 0.01;
  p.ramp_s = 0.002;
  return p;
}

Eigen::Matrix4d plant_gain() {
  Eigen::Matrix4d g;
  g << 1.0, 0.2, 0.1, 0.0, 0.1, 1.0, 0.0, 0.1, 0.2, 0.0, 1.0, 0.3, 0.0, 0.1, 0.2, 1.0;
  return 20e-6 * g;
}

/// y[n] = G0·f(u[n−1]) + noise, u[n] = −K0·y[n] + d[n] (d added by the generator).
struct Rig {
  Eigen::Matrix4d g0 = plant_gain();
  Eigen::Matrix4d k0 = 5e3 * Eigen::Matrix4d::Identity();
  double noise_m = 0.0;
  std::function<double(double)> nonlinearity = [](double u) { return u; };
  double gain_step_after_s = -1.0;   // from then on the plant gain is `gain_step` times larger
  double gain_step = 3.0;
  double drift_after_s = -1.0;       // from then on x_D drifts off at 1 µm/ms

  std::unique_ptr<Multisine> gen = std::make_unique<Multisine>();
  std::unique_ptr<MultisineAnalyser> analyser;
  std::size_t step_allocations = 0;
  double max_jump_a = 0.0;
  std::uint64_t cycles = 0;

  explicit Rig(const MultisineSchedule& s) {
    gen->load(s);
    analyser = std::make_unique<MultisineAnalyser>(*gen);
  }

  void run(std::uint64_t max_cycles = 2'000'000) {
    std::mt19937_64 rng(11);
    std::normal_distribution<double> noise(0.0, 1.0);
    Eigen::Vector4d u_prev = Eigen::Vector4d::Zero(), d_prev = Eigen::Vector4d::Zero();
    gen->start();
    while ((gen->status() == RunStatus::running || cycles == 0) && cycles < max_cycles) {
      const double t = static_cast<double>(cycles) * kCycleS;
      Eigen::Vector4d fu;
      for (int i = 0; i < 4; ++i) fu(i) = nonlinearity(u_prev(i));
      Eigen::Vector4d y = (gain_step_after_s >= 0 && t > gain_step_after_s ? gain_step : 1.0) * g0 * fu;
      for (int i = 0; i < 4; ++i) y(i) += noise_m * noise(rng);
      if (drift_after_s >= 0 && t > drift_after_s) y(0) += (t - drift_after_s) * 1e-3;
      const Eigen::Vector4d u_c = -k0 * y;
      CycleSignals sig;
      for (int i = 0; i < 4; ++i) {
        sig.position_m[i] = y(i);
        sig.current_a[i] = u_c(i);
      }
      const std::size_t before = test_support::allocations_so_far();
      gen->step(sig);
      step_allocations += test_support::allocations_so_far() - before;
      Eigen::Vector4d d;
      for (int i = 0; i < 4; ++i) {
        u_prev(i) = sig.current_a[i];
        d(i) = sig.current_a[i] - u_c(i);
      }
      max_jump_a = std::max(max_jump_a, (d - d_prev).cwiseAbs().maxCoeff());
      d_prev = d;
      ++cycles;
      analyser->service();   // off the cycle: between cycles, as in virtual time
    }
    analyser->service();
  }

  /// G = Y·U⁻¹ and S_i = U·D⁻¹ of one line from its four blocks' records.
  void estimate(int line, Matrix4cd& g, Matrix4cd& s_i, double& f_hz) const {
    Matrix4cd y, u, d;
    const int lines = gen->schedule().line_count();
    for (int b = 0; b < 4; ++b) {
      const PointRecord& r = analyser->record(static_cast<std::uint32_t>(b * lines + line));
      EXPECT_EQ(r.experiment, b);
      EXPECT_EQ(r.point_index, line);
      f_hz = r.frequency_hz;
      for (int i = 0; i < 4; ++i) {
        y(i, b) = r.lock_in.mean[ch_x_d + i];
        u(i, b) = r.lock_in.mean[ch_i_x_d + i];
        d(i, b) = r.excitation[i];
      }
    }
    g = y * u.inverse();
    s_i = u * d.inverse();
  }
};

void expect_throws_naming(const MultisinePlan& plan, const std::string& field) {
  try {
    (void)compile_multisine_plan(plan, kCycleS);
    FAIL() << "expected an error naming " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind(field + " = ", 0), 0u) << e.what();
  }
}
}  // namespace

TEST(MultisinePlan, OddLinesOfTheLogGridDetectionLinesAndOrthogonalSigns) {
  const MultisineSchedule s = compile_multisine_plan(MultisinePlan{}, kCycleS);
  EXPECT_EQ(s.period_samples, 20000u);
  EXPECT_DOUBLE_EQ(s.line_spacing_hz(), 1.0);
  ASSERT_FALSE(s.excited.empty());
  EXPECT_EQ(s.excited.front(), 1u);
  EXPECT_EQ(s.excited.back(), 749u);   // 750 Hz → the nearest odd harmonic, a tie to the lower
  for (std::size_t l = 0; l < s.excited.size(); ++l) {
    EXPECT_EQ(s.excited[l] % 2, 1u);
    if (l > 0) {
      EXPECT_GT(s.excited[l], s.excited[l - 1]);
    }
  }
  // 36 log points 1–750 Hz: below ~5 Hz the grid is denser than the odd lines and merges.
  EXPECT_EQ(s.line_count(), 28);
  // Every line between the first and last excited one is either excited or a detection line.
  EXPECT_EQ(s.excited.size() + s.detection_odd.size() + s.detection_even.size(), s.excited.back() - s.excited.front() + 1);
  for (auto k : s.detection_odd) EXPECT_EQ(k % 2, 1u);
  for (auto k : s.detection_even) EXPECT_EQ(k % 2, 0u);
  // nominal: shaping periods and blocks, each behind a ramp and a settle, and the ramp out
  const std::uint64_t lead = s.ramp_samples + s.settle_samples;
  EXPECT_EQ(s.nominal_samples, 2 * (lead + 20000) + 4 * (lead + 4 * 20000) + s.ramp_samples);
  EXPECT_EQ(s.records_planned(), 4 * s.line_count());
  // Extra lines at a mode land on their own odd harmonics.
  MultisinePlan dense;
  dense.extra_frequencies_hz = {590.2, 595.0, 600.0, 605.3};
  const MultisineSchedule d = compile_multisine_plan(dense, kCycleS);
  for (std::uint32_t k : {591u, 595u, 599u, 605u}) EXPECT_NE(std::find(d.excited.begin(), d.excited.end(), k), d.excited.end()) << k;
  // The sign patterns of the four inputs are orthogonal over 4, 8 and 16 blocks.
  for (int blocks : {4, 8, 16})
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        int dot = 0;
        for (int b = 0; b < blocks; ++b) dot += block_sign(i, b) * block_sign(j, b);
        EXPECT_EQ(dot, i == j ? blocks : 0) << blocks << " " << i << " " << j;
      }
}

TEST(MultisinePlan, BadFieldsAreNamed) {
  const auto with = [](auto change) {
    MultisinePlan p;
    change(p);
    return p;
  };
  expect_throws_naming(with([](MultisinePlan& p) { p.f_min_hz = -1; }), "f_min_hz");
  expect_throws_naming(with([](MultisinePlan& p) { p.f_max_hz = 6000; }), "f_max_hz");
  expect_throws_naming(with([](MultisinePlan& p) { p.points = 0; }), "points");
  expect_throws_naming(with([](MultisinePlan& p) { p.extra_frequencies_hz = {10, NAN}; }), "extra_frequencies_hz");
  expect_throws_naming(with([](MultisinePlan& p) { p.period_s = 0.5; }), "period_s");   // 2 Hz spacing > 1 Hz start
  expect_throws_naming(with([](MultisinePlan& p) { p.period_s = 100; }), "period_s");
  expect_throws_naming(with([](MultisinePlan& p) { p.periods = 1; }), "periods");
  expect_throws_naming(with([](MultisinePlan& p) { p.periods = 64; p.orthogonal_blocks = 16; }), "periods");  // recording too long
  expect_throws_naming(with([](MultisinePlan& p) { p.orthogonal_blocks = 5; }), "orthogonal_blocks");
  expect_throws_naming(with([](MultisinePlan& p) { p.shaping_periods = 9; }), "shaping_periods");
  expect_throws_naming(with([](MultisinePlan& p) { p.target_displacement_m = 50e-6; }), "target_displacement_m");
  expect_throws_naming(with([](MultisinePlan& p) { p.max_amplitude_a = 9; }), "max_amplitude_a");
  expect_throws_naming(with([](MultisinePlan& p) { p.initial_amplitude_a = 2; }), "initial_amplitude_a");
  expect_throws_naming(with([](MultisinePlan& p) { p.current_amplitude_limit_a = 0; }), "current_amplitude_limit_a");
  expect_throws_naming(with([](MultisinePlan& p) { p.peak_fraction = 0.9; }), "peak_fraction");
  expect_throws_naming(with([](MultisinePlan& p) { p.settle_s = -1; }), "settle_s");
  expect_throws_naming(with([](MultisinePlan& p) { p.envelope_guard = 0.05; }), "envelope_guard");
  expect_throws_naming(with([](MultisinePlan& p) { p.current_limit_a = 0; }), "current_limit_a");
}

// x[n] = Σ a·cos(2πkn/N + φ) ⇒ (2/N)·Σ x·e^{−j2πkn/N} = a·e^{jφ} at the lines and 0 elsewhere.
TEST(MultisineTables, PeriodHasTheLinesItWasGivenAndALowCrestFactor) {
  const MultisineSchedule s = compile_multisine_plan(MultisinePlan{}, kCycleS);
  std::vector<double> a(s.excited.size()), phi(s.excited.size());
  for (std::size_t l = 0; l < a.size(); ++l) {
    a[l] = 0.01 * (1.0 + l % 3);
    phi[l] = 0.37 * static_cast<double>(l) - 1.0;
  }
  std::vector<double> x(s.period_samples);
  synthesise_period(s.excited, a, phi, x);
  const auto spectrum = line_spectrum(x);
  for (std::size_t l = 0; l < a.size(); ++l)
    EXPECT_LT(std::abs(spectrum[s.excited[l]] - std::polar(a[l], phi[l])), 1e-12) << l;
  for (auto k : s.detection_even) EXPECT_LT(std::abs(spectrum[k]), 1e-12);
  // crest factor: the clipping iteration against one random start without it
  const std::vector<double> flat(s.excited.size(), 0.02);
  std::vector<double> random_start(s.period_samples), optimised(s.period_samples);
  synthesise_period(s.excited, flat, crest_factor_phases(s.excited, flat, s.period_samples, 5, 0, 1), random_start);
  synthesise_period(s.excited, flat, crest_factor_phases(s.excited, flat, s.period_samples, 5), optimised);
  const double cf_random = crest_factor(random_start), cf = crest_factor(optimised);
  std::printf("crest factor: random phases %.2f, optimised %.2f (%zu lines)\n", cf_random, cf, s.excited.size());
  EXPECT_LT(cf, 2.8);
  EXPECT_LT(cf, 0.8 * cf_random);
  // a pure cosine has crest factor √2
  std::vector<double> one(1000);
  synthesise_period({7}, {1.0}, {0.0}, one);
  EXPECT_NEAR(crest_factor(one), std::sqrt(2.0), 1e-9);
}

TEST(Multisine, OrthogonalBlocksGiveThePlantAndTheInputSensitivityWithoutAllocating) {
  const MultisineSchedule s = compile_multisine_plan(short_plan(), kCycleS);
  Rig rig(s);
  rig.run();
  ASSERT_EQ(rig.gen->status(), RunStatus::completed);
  EXPECT_EQ(rig.step_allocations, 0u);
  // no back-off; in virtual time the wait for the analyser's shaped tables is one cycle each
  EXPECT_EQ(rig.cycles, s.nominal_samples + s.shaping_periods);
  ASSERT_EQ(rig.analyser->records_published(), static_cast<std::uint32_t>(s.records_planned()));
  double worst_g = 0.0, worst_s = 0.0;
  for (int l = 0; l < s.line_count(); ++l) {
    Matrix4cd g, s_i;
    double f = 0.0;
    rig.estimate(l, g, s_i, f);
    const std::complex<double> z1 = std::polar(1.0, -2.0 * std::numbers::pi * f * kCycleS);
    const Matrix4cd g_exact = rig.g0.cast<std::complex<double>>() * z1;
    const Matrix4cd s_exact = (Matrix4cd::Identity() + rig.k0.cast<std::complex<double>>() * g_exact).inverse();
    worst_g = std::max(worst_g, (g - g_exact).norm() / g_exact.norm());
    worst_s = std::max(worst_s, (s_i - s_exact).norm() / s_exact.norm());
  }
  // The recording holds float samples (24-bit mantissa): relative errors of ~1e-7 per sample.
  EXPECT_LT(worst_g, 1e-5);
  EXPECT_LT(worst_s, 1e-5);
  // Shaping brought every line that no cap held near the target (|y| largest over the sensors): within
  // a factor 2, because the blocks play new tables whose independent phases sum the four inputs'
  // contributions at a sensor differently from the shaping period (here up to 1.5×).
  const int lines = s.line_count();
  for (int l = 0; l < lines; ++l) {
    const PointRecord& r = rig.analyser->record(static_cast<std::uint32_t>(l));
    double y = 0.0;
    for (int c = 0; c < 4; ++c) y = std::max(y, std::abs(r.lock_in.mean[ch_x_d + c]));
    if (!r.amplitude_limited) {
      EXPECT_GT(y, 0.5 * s.target_displacement_m) << r.frequency_hz;
      EXPECT_LT(y, 2.0 * s.target_displacement_m) << r.frequency_hz;
    }
    EXPECT_EQ(r.adaptations, 2);
    EXPECT_NEAR(r.lock_in.coherence[ch_x_d], 1.0, 1e-9);
  }
  // Cross-fades, never jumps: the largest step of one input's excitation is what its fastest line
  // makes between two samples, summed over the lines (bounded by Σ a·ωT).
  double bound = 0.0;
  for (double a : rig.analyser->line_amplitudes()) bound += a;
  EXPECT_LT(rig.max_jump_a, bound * 2.0 * std::numbers::pi * s.frequency_hz(s.excited.back()) * kCycleS);
  const DistortionReport nl = rig.analyser->distortion();
  EXPECT_FALSE(nl.odd_shows) << nl.summary;
  EXPECT_FALSE(nl.even_shows) << nl.summary;
}

// White sensor noise σ: per period X_p has E|X_p|² = 4σ²/N, so the variance of the mean over P
// periods is 4σ²/(N·P) at every line.
TEST(Multisine, NoiseVarianceComesFromThePeriodToPeriodSpread) {
  MultisinePlan p = short_plan();
  p.periods = 8;
  const MultisineSchedule s = compile_multisine_plan(p, kCycleS);
  Rig rig(s);
  rig.noise_m = 0.5e-6;
  rig.k0.setZero();   // open loop: the noise reaches the sensors unfiltered
  rig.run();
  ASSERT_EQ(rig.gen->status(), RunStatus::completed);
  double sum = 0.0;
  int n = 0;
  for (std::uint32_t i = 0; i < rig.analyser->records_published(); ++i)
    for (int c = 0; c < 4; ++c, ++n) sum += rig.analyser->record(i).lock_in.variance[ch_x_d + c];
  const double expected = 4.0 * rig.noise_m * rig.noise_m / (s.period_samples * s.periods);
  EXPECT_NEAR(sum / n, expected, 0.1 * expected);
  const DistortionReport nl = rig.analyser->distortion();
  // noise alone at the detection lines: their power equals the variance of the mean there
  for (int c = 0; c < 4; ++c) {
    EXPECT_NEAR(nl.levels.odd_noise_m2[c], expected, 0.15 * expected);
    EXPECT_LT(std::abs(nl.odd_over_noise_db[c]), 1.5) << c;
    EXPECT_LT(std::abs(nl.even_over_noise_db[c]), 1.5) << c;
  }
  EXPECT_FALSE(nl.odd_shows || nl.even_shows) << nl.summary;
}

// y = G0·(u + c·u²) puts power on the even lines, y = G0·(u + c·u³) on the unexcited odd ones.
TEST(Multisine, NonlinearDistortionShowsOnTheUnexcitedLinesOfItsOrder) {
  const MultisineSchedule s = compile_multisine_plan(short_plan(), kCycleS);
  {
    // open loop: under feedback the even products come back through the controller and mix with
    // the excitation into odd lines as well
    Rig rig(s);
    rig.k0.setZero();
    rig.noise_m = 0.02e-6;
    rig.nonlinearity = [](double u) { return u + 2.0 * u * u; };
    rig.run();
    const DistortionReport nl = rig.analyser->distortion();
    EXPECT_TRUE(nl.even_shows) << nl.summary;
    EXPECT_FALSE(nl.odd_shows) << nl.summary;
    EXPECT_NE(nl.summary.find("even-order"), std::string::npos) << nl.summary;
  }
  {
    Rig rig(s);
    rig.k0.setZero();
    rig.noise_m = 0.02e-6;
    rig.nonlinearity = [](double u) { return u + 20.0 * u * u * u; };
    rig.run();
    const DistortionReport nl = rig.analyser->distortion();
    EXPECT_TRUE(nl.odd_shows) << nl.summary;
    EXPECT_FALSE(nl.even_shows) << nl.summary;
  }
}

TEST(Multisine, GuardBacksOffAndMeasuresTheBlockAfresh) {
  MultisinePlan p = short_plan();
  p.displacement_limit_m = 12e-6;
  p.target_displacement_m = 3e-6;   // more than the envelope allows: shaping puts the peaks at 0.6 × 12 µm
  const MultisineSchedule s = compile_multisine_plan(p, kCycleS);
  Rig rig(s);
  // 50 ms into the first block the response grows 1.5×: its peaks cross the guard (0.8 × 12 µm),
  // not the envelope
  rig.gain_step = 1.5;
  rig.gain_step_after_s = 2 * (s.ramp_samples + s.settle_samples + s.period_samples) * kCycleS + 0.05;
  rig.run();
  ASSERT_EQ(rig.gen->status(), RunStatus::completed) << describe(rig.gen->abort_snapshot(), rig.gen->abort_reason());
  const MultisineMeasurement& first_block = rig.gen->measurement(static_cast<std::uint32_t>(s.shaping_periods));
  EXPECT_GE(first_block.backoffs, 1);
  EXPECT_LT(first_block.scale, 0.51);
  EXPECT_LE(first_block.peak_displacement_m, 0.8 * p.displacement_limit_m);
  EXPECT_GT(rig.cycles, s.nominal_samples + s.shaping_periods);   // the block was measured again
  EXPECT_EQ(rig.step_allocations, 0u);
}

TEST(Multisine, LeavingTheEnvelopeAbortsAndKeepsTheFinishedBlocks) {
  const MultisineSchedule s = compile_multisine_plan(short_plan(), kCycleS);
  Rig rig(s);
  const std::uint64_t lead = s.ramp_samples + s.settle_samples;
  // during the third block's recording x_D drifts off at 1 µm/ms
  rig.drift_after_s = (2 * (lead + s.period_samples) + 2 * (lead + 4 * s.period_samples) + lead + 100) * kCycleS;
  rig.run();
  ASSERT_EQ(rig.gen->status(), RunStatus::aborted);
  EXPECT_EQ(rig.gen->abort_reason(), AbortReason::displacement_envelope);
  EXPECT_EQ(rig.analyser->records_published(), static_cast<std::uint32_t>(2 * s.line_count()));
  const AbortSnapshot& at = rig.gen->abort_snapshot();
  EXPECT_STREQ(at.channel, "x_D");
  EXPECT_EQ(at.block, 2);
  const std::string text = describe(at, rig.gen->abort_reason());
  EXPECT_NE(text.find("multisine block 3"), std::string::npos) << text;
  EXPECT_EQ(rig.step_allocations, 0u);
}

TEST(Multisine, RequestedAbortStopsAndLoadIsRefusedWhileRunning) {
  const MultisineSchedule s = compile_multisine_plan(short_plan(), kCycleS);
  auto gen = std::make_unique<Multisine>();
  ASSERT_TRUE(gen->load(s));
  MultisineAnalyser analyser(*gen);
  gen->start();
  CycleSignals sig;
  for (int k = 0; k < 100; ++k) gen->step(sig);
  EXPECT_EQ(gen->status(), RunStatus::running);
  EXPECT_FALSE(gen->load(s));
  gen->request_abort();
  for (int k = 0; k < 1000; ++k) gen->step(sig);
  EXPECT_EQ(gen->status(), RunStatus::aborted);
  EXPECT_EQ(gen->abort_reason(), AbortReason::requested);
}
