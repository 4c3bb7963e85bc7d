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

// Pure noise has no consistent coefficient: γ² ≈ 1/M; a sine buried in noise has γ² close to 1.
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
  EXPECT_LT(r.coherence[ch_y_d], 0.6);
  EXPECT_NEAR(std::abs(r.mean[ch_x_d]), 1.0, 0.03);
}

TEST(LockIn, EmptyBankReportsZeros) {
  LockInBank bank;
  bank.reset(10);
  const LockInResult r = bank.result();
  EXPECT_EQ(r.blocks, 0u);
  EXPECT_EQ(r.mean[ch_x_d], std::complex<double>(0.0, 0.0));
}
