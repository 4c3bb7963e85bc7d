#pragma once
/// @file
/// Lock-in (single-bin DFT) accumulators for the stepped sine, realtime safe (fixed size, no
/// allocation, nothing throws).
///
/// For a point at the coherent frequency f = P/(N·T_s) (P whole periods in N samples) every channel
/// x is correlated with the excitation phase θ_n = 2π·P·n/N over one block of N samples:
///
///     X_b = (2/N) · Σ_{n=0}^{N−1} x[n] · e^{−jθ_n}
///
/// so that x[n] = Re(X·e^{jθ_n}) + (everything else) gives back X exactly; a constant offset and
/// every harmonic k·f (k ≥ 2, below Nyquist) sum to zero over the whole periods, and asynchronous
/// noise falls as 1/√N. M blocks are accumulated; per channel the bank keeps ΣX_b and Σ|X_b|², from
/// which the mean coefficient X̄ = ΣX_b/M and the block coherence
///
///     γ² = |ΣX_b|² / (M · Σ|X_b|²)      (1 for a perfectly repeatable response, → 1/M for noise)
///
/// follow, and the variance of the mean from the block-to-block spread,
///
///     σ²_X̄ = (Σ|X_b|² − |ΣX_b|²/M) / (M·(M − 1))   (M ≥ 2; the noise power left in X̄)
///
/// Because every block holds whole periods, the excitation itself has the same X_b in
/// every block, so γ² of a channel is its coherence with the excitation (Bendat–Piersol form).

#include <array>
#include <complex>
#include <cstdint>

namespace rt::excite {

/// Channels of one lock-in sample: radial sensor positions (m), axial position (m), radial current
/// demands as sent (A, controller output plus excitation), axial current demand (A), the excitation
/// itself (A).
enum Channel : int {
  ch_x_d = 0, ch_y_d, ch_x_nd, ch_y_nd, ch_z,
  ch_i_x_d, ch_i_y_d, ch_i_x_nd, ch_i_y_nd, ch_i_z,
  ch_excitation,
  kChannelCount
};

using ChannelSample = std::array<double, kChannelCount>;
using ChannelCoefficients = std::array<std::complex<double>, kChannelCount>;

/// The coefficients of one finished point (all blocks).
struct LockInResult {
  ChannelCoefficients mean{};                 ///< X̄ per channel (amplitude units of the channel)
  std::array<double, kChannelCount> coherence{};  ///< γ² per channel, see file comment
  std::array<double, kChannelCount> variance{};   ///< σ²_X̄ per channel (units², 0 with one block), see file comment
  std::uint32_t blocks = 0;                   ///< M
  std::uint32_t samples_per_block = 0;        ///< N
};

class LockInBank {
 public:
  /// Starts a new point: clears all sums. `samples_per_block` must be > 0.
  void reset(std::uint32_t samples_per_block) noexcept;
  /// Adds one sample taken at block sample index n with the reference e^{−jθ_n} given by its
  /// cosine and sine (θ_n of the excitation). Closes a block after N samples.
  void add(const ChannelSample& sample, double cos_theta, double sin_theta) noexcept;
  std::uint32_t blocks_done() const noexcept { return blocks_; }
  /// Mean coefficient and coherence over the finished blocks (zeros when none).
  LockInResult result() const noexcept;

 private:
  std::uint32_t n_per_block_ = 1;
  std::uint32_t n_in_block_ = 0;
  std::uint32_t blocks_ = 0;
  std::array<double, kChannelCount> block_re_{}, block_im_{};
  std::array<double, kChannelCount> sum_re_{}, sum_im_{}, sum_power_{};
};

}  // namespace rt::excite
