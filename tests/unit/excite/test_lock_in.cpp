#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "rt/excite/lock_in.hpp"

using namespace rt::excite;

namespace {
constexpr double kPi = std::numbers::pi;
}

// x[n] = A·cos(θ_n + φ) + offset + harmonics  ⇒  X = A·e^{jφ} exactly (closed form of the single-bin DFT).
TEST(LockIn, RecoversAmplitudeAndPhaseAndRejectsOffsetAndHarmonics) {
  const std::uint32_t n_block = 80, periods = 3;  // 750 Hz at 20 kHz
  LockInBank bank;
  bank.reset(n_block);
  const double a = 2.5e-6, phi = 0.7;
  for (std::uint32_t b = 0; b < 4; ++b)
    for (std::uint32_t n = 0; n < n_block; ++n) {
      const double th = 2.0 * kPi * periods * n / n_block;
      ChannelSample x{};
      x[ch_x_d] = a * std::cos(th + phi) + 1e-4 + 0.3 * a * std::cos(2 * th + 0.1) + 0.2 * a * std::sin(3 * th);
      x[ch_i_x_d] = -1.5 * std::sin(th);  // −1.5·sin θ = Re(1.5j·e^{jθ})
      x[ch_excitation] = 1.0;             // pure DC
      bank.add(x, std::cos(th), std::sin(th));
    }
  const LockInResult r = bank.result();
  EXPECT_EQ(r.blocks, 4u);
  EXPECT_NEAR(r.mean[ch_x_d].real(), a * std::cos(phi), 1e-15);
  EXPECT_NEAR(r.mean[ch_x_d].imag(), a * std::sin(phi), 1e-15);
  EXPECT_NEAR(r.mean[ch_i_x_d].real(), 0.0, 1e-12);
  EXPECT_NEAR(r.mean[ch_i_x_d].imag(), 1.5, 1e-12);
  EXPECT_NEAR(std::abs(r.mean[ch_excitation]), 0.0, 1e-12);
  EXPECT_NEAR(r.coherence[ch_x_d], 1.0, 1e-12);
}

// A sine buried in noise has γ² close to 1 (the pure-noise channel's law is the next test's).
TEST(LockIn, CoherenceSeparatesNoiseFromResponse) {
  const std::uint32_t n_block = 400, periods = 2, blocks = 8;
  LockInBank bank;
  bank.reset(n_block);
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (std::uint32_t b = 0; b < blocks; ++b)
    for (std::uint32_t n = 0; n < n_block; ++n) {
      const double th = 2.0 * kPi * periods * n / n_block;
      ChannelSample x{};
      x[ch_y_d] = noise(rng);
      x[ch_x_d] = std::cos(th) + 0.2 * noise(rng);
      bank.add(x, std::cos(th), std::sin(th));
    }
  const LockInResult r = bank.result();
  EXPECT_GT(r.coherence[ch_x_d], 0.99);
  EXPECT_LT(r.coherence[ch_y_d], r.coherence[ch_x_d]);
  EXPECT_NEAR(std::abs(r.mean[ch_x_d]), 1.0, 0.03);
}

// Pure white noise over M blocks of whole periods: each block's coefficient is a circular complex
// Gaussian, so γ² = |ΣX_b|² / (M·Σ|X_b|²) follows Beta(1, M−1) exactly: mean 1/M and
// P(γ² > x) = (1 − x)^(M−1). Checked over 4000 independent banks (fixed seed) against both; the
// tolerances are 4.5 standard errors of the estimates (a bias of a tenth of 1/M fails).
TEST(LockIn, PureNoiseCoherenceFollowsItsClosedFormLaw) {
  constexpr std::uint32_t n_block = 40, periods = 3, blocks = 8, trials = 4000;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  double sum = 0.0;
  std::uint32_t above_quarter = 0;
  LockInBank bank;
  for (std::uint32_t t = 0; t < trials; ++t) {
    bank.reset(n_block);
    for (std::uint32_t b = 0; b < blocks; ++b)
      for (std::uint32_t n = 0; n < n_block; ++n) {
        const double th = 2.0 * kPi * periods * n / n_block;
        ChannelSample x{};
        x[ch_y_d] = noise(rng);
        bank.add(x, std::cos(th), std::sin(th));
      }
    const double g2 = bank.result().coherence[ch_y_d];
    sum += g2;
    above_quarter += g2 > 0.25 ? 1 : 0;
  }
  const double m = blocks;
  const double mean = 1.0 / m;                                       // 0.125
  const double sd = std::sqrt((m - 1.0) / (m * m * (m + 1.0)));      // Beta(1, M−1): 0.110
  EXPECT_NEAR(sum / trials, mean, 4.5 * sd / std::sqrt(trials));     // ±0.0078
  const double p = std::pow(1.0 - 0.25, m - 1.0);                    // 0.1335
  EXPECT_NEAR(static_cast<double>(above_quarter) / trials, p, 4.5 * std::sqrt(p * (1 - p) / trials));  // ±0.024
}

// The variance of the mean from the block-to-block spread against its closed form: white noise of
// σ gives E|X_b|² = 4σ²/N per block, so the variance of the mean over M blocks is 4σ²/(N·M), with or
// without a sine under the noise (the sine is the same in every block and drops out of the spread).
TEST(LockIn, VarianceOfTheMeanFollowsTheNoiseAndNotTheSine) {
  constexpr std::uint32_t n_block = 400, periods = 2, blocks = 8, trials = 40;
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0.0, 1.0);
  double variance_sum = 0.0, sine_variance_sum = 0.0;
  int noise_channels = 0;
  LockInBank bank;
  for (std::uint32_t trial = 0; trial < trials; ++trial) {
    bank.reset(n_block);
    for (std::uint32_t b = 0; b < blocks; ++b)
      for (std::uint32_t n = 0; n < n_block; ++n) {
        const double th = 2.0 * kPi * periods * n / n_block;
        ChannelSample x{};
        x[ch_x_d] = std::cos(th) + 0.2 * noise(rng);
        for (int c = ch_y_d; c < kChannelCount; ++c) x[c] = noise(rng);
        bank.add(x, std::cos(th), std::sin(th));
      }
    const LockInResult r = bank.result();
    sine_variance_sum += r.variance[ch_x_d];
    for (int c = ch_y_d; c < kChannelCount; ++c, ++noise_channels) variance_sum += r.variance[c];
  }
  // each estimate has 2(M − 1) = 14 degrees of freedom (relative std 0.38): the mean of 400 within
  // 8 % (4 standard errors); the sine channel's own noise (σ 0.2) over 40 trials within 25 %
  const double expected = 4.0 / (n_block * blocks);
  EXPECT_NEAR(variance_sum / noise_channels, expected, 0.08 * expected);
  EXPECT_NEAR(sine_variance_sum / trials, 0.04 * expected, 0.25 * 0.04 * expected);
}

TEST(LockIn, VarianceNeedsTwoBlocks) {
  LockInBank bank;
  bank.reset(4);
  for (std::uint32_t n = 0; n < 4; ++n) {
    ChannelSample x{};
    x[ch_x_d] = n % 2 ? 1.0 : -1.0;
    bank.add(x, 1.0, 0.0);
  }
  EXPECT_EQ(bank.result().blocks, 1u);
  EXPECT_EQ(bank.result().variance[ch_x_d], 0.0);
}

TEST(LockIn, EmptyBankReportsZeros) {
  LockInBank bank;
  bank.reset(10);
  const LockInResult r = bank.result();
  EXPECT_EQ(r.blocks, 0u);
  EXPECT_EQ(r.mean[ch_x_d], std::complex<double>(0.0, 0.0));
}
