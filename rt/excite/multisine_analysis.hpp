#pragma once
/// @file
/// The multisine's work off the cycle: period tables, amplitude shaping, and the DFT of the recorded
/// samples into lines, noise variances and the nonlinear distortion level.
///
/// `MultisineAnalyser::service()` is called from the job thread (or, in virtual time, between
/// cycles) and does whatever the generator has finished since the last call:
///   - after a shaping period: the new amplitude spectrum (rt/excite/multisine_plan.hpp) and, for it,
///     new crest-factor-minimised tables, committed to the generator's staging bank;
///   - after a block: one `PointRecord` per excited line, in the stepped sine's shape. Per channel
///     each recorded period p gives X_p(k) = (2/N)·Σ x[n]·e^{−j2πkn/N} (FFT, n the table index);
///     the record holds the mean X̄ over the P periods, the period coherence
///     γ² = |ΣX_p|²/(P·Σ|X_p|²) and the noise variance of the mean from the period-to-period spread,
///     σ²_X̄ = Σ|X_p − X̄|²/(P·(P − 1)); `excitation` holds every input's line coefficient
///     g·σ_i·a·e^{jφ_i}.
///
/// ## Nonlinear distortion (best linear approximation, detection lines)
/// A linear plant answers only at the excited (odd) lines. Even-order nonlinearities put power on
/// the even lines, odd-order ones on the unexcited odd lines. Per sensor, over the detection lines
/// of every block, the mean power of X̄ is compared with the mean noise variance there (what noise
/// alone leaves in X̄): pure noise gives a ratio of 1 (F-distributed; with hundreds of lines within a
/// few per cent), so a ratio above kDistortionShowsRatio (6 dB) says that distortion shows. The
/// levels are also given relative to the response at the excited lines.

#include <array>
#include <atomic>
#include <complex>
#include <cstdint>
#include <string>
#include <vector>

#include "rt/excite/excitation_run.hpp"
#include "rt/excite/multisine.hpp"

namespace rt::excite {

/// Detection-line power above this multiple of the noise variance means nonlinear distortion shows.
inline constexpr double kDistortionShowsRatio = 4.0;

/// Per sensor (x_D, y_D, x_ND, y_ND), powers of the mean coefficients (m²), mean over the lines.
struct DistortionLevels {
  std::array<double, 4> excited_m2{};     ///< |X̄|² at the excited lines
  std::array<double, 4> odd_m2{};         ///< |X̄|² at the unexcited odd lines
  std::array<double, 4> even_m2{};        ///< |X̄|² at the even lines
  std::array<double, 4> odd_noise_m2{};   ///< σ²_X̄ at the unexcited odd lines (noise alone)
  std::array<double, 4> even_noise_m2{};  ///< σ²_X̄ at the even lines
  int blocks = 0;
  int odd_lines = 0, even_lines = 0;      ///< per block
};

struct DistortionReport {
  DistortionLevels levels;
  std::array<double, 4> odd_db{}, even_db{}, noise_db{};       ///< relative to the excited lines, dB
  std::array<double, 4> odd_over_noise_db{}, even_over_noise_db{};
  bool odd_shows = false, even_shows = false;
  std::string summary;                    ///< one line for the operator
};
DistortionReport distortion_report(const DistortionLevels& levels);

class MultisineAnalyser {
 public:
  /// Designs the first tables (flat `initial_amplitude_a`, crest-factor phases) and commits them to
  /// the loaded generator (off the cycle, before start). Keeps a reference to the generator.
  explicit MultisineAnalyser(Multisine& generator);
  /// Does the pending work (see file comment); returns the number of measurements handled.
  int service();

  std::uint32_t records_published() const noexcept { return published_.load(std::memory_order_acquire); }
  std::uint32_t records_planned() const noexcept { return static_cast<std::uint32_t>(records_.size()); }
  const PointRecord& record(std::uint32_t i) const noexcept { return records_[i]; }
  /// Over the blocks analysed so far.
  DistortionReport distortion() const { return distortion_report(levels_); }
  /// The amplitude per excited line (A, at table scale 1) of the tables played last.
  const std::vector<double>& line_amplitudes() const noexcept { return amplitudes_; }
  /// Crest factor of each input's table played last.
  const std::array<double, kRadialInputCount>& crest_factors() const noexcept { return crest_factors_; }

 private:
  struct Bank {
    std::vector<double> amplitude;                                   // per excited line
    std::array<std::vector<double>, kRadialInputCount> phase;        // per input, per line
  };
  void design_tables(const std::vector<double>& amplitudes);
  void shape(std::uint32_t measurement);
  void analyse_block(std::uint32_t measurement);
  /// X_p(k) of channel `channel`, period `period` of measurement `measurement`, in table phase.
  std::vector<std::complex<double>> period_spectrum(std::uint32_t measurement, int channel, std::uint32_t period) const;

  Multisine& generator_;
  std::array<Bank, 2> banks_{};
  std::vector<double> amplitudes_;
  std::vector<bool> line_limited_;
  std::array<double, kRadialInputCount> crest_factors_{};
  int commits_ = 0;
  int shaping_done_ = 0;
  std::uint32_t next_measurement_ = 0;
  std::vector<PointRecord> records_;       // preallocated: lines × blocks
  std::atomic<std::uint32_t> published_{0};
  DistortionLevels levels_{};
};

}  // namespace rt::excite
