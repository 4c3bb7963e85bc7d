#pragma once
/// @file
/// What a rotation test shows (paper §5.2, Figs. 13–14), computed from full-rate loop samples that
/// cover whole revolutions at a steady speed.
///
/// The 1× (synchronous) part of a signal p is the single-bin DFT at the encoder angle,
/// X₁ = (2/N)·Σ p_k·e^{−jθ_k}, so p = A·cos(θ + φ) gives X₁ = A·e^{jφ}. The levitation currents are
/// taken in the stationary xy frame of the force (i_x + j·i_y = (i_d + j·i_q)·e^{jθ_e},
/// rt/loop/frame_transform.hpp), where a synchronous force is a 1× signal as well.
#include <array>
#include <complex>
#include <vector>

#include "rt/loop/frame_transform.hpp"
#include "rt/telemetry/sample.hpp"

namespace commission {

/// One bearing end (D = 0, ND = 1) during the recording.
struct EndRotationMetrics {
  std::array<std::complex<double>, 2> position_1x_m{};  ///< X₁ of the x and y sensor, m
  double sync_amplitude_m = 0.0;       ///< max(|X₁ₓ|, |X₁ᵧ|), the server's `sync_amplitude_m`
  double orbit_peak_m = 0.0;           ///< 0-peak: max |(x, y) − reference|
  std::array<double, 2> position_rms_m{};  ///< RMS of x and y about their own mean (the fluctuation)
  std::array<double, 2> position_half_peak_to_peak_m{};  ///< (max − min)/2 of x and y
  std::array<std::complex<double>, 2> current_1x_a{};  ///< X₁ of the measured i_x and i_y, A
  double current_1x_amplitude_a = 0.0; ///< max(|X₁|) of i_x, i_y
  double mean_current_a = 0.0;         ///< |mean (i_x, i_y)|: the static (gravity) part
  double rms_current_a = 0.0;          ///< √mean |i_dq|², the paper's "steady state RMS current"
};

struct RotationMetrics {
  std::size_t samples = 0;
  double revolutions = 0.0;            ///< unwrapped angle advanced / 2π
  double mean_speed_rad_s = 0.0;       ///< revolutions·2π over the recorded time
  std::array<EndRotationMetrics, 2> ends{};
};

/// Metrics of `samples` (consecutive loop cycles). The encoder angle is unwrapped sample to sample,
/// so the recording must not skip more than half a revolution between two samples.
/// Throws std::invalid_argument for fewer than two samples.
RotationMetrics rotation_metrics(const std::vector<rt::telemetry::Sample>& samples,
                                 const rt::loop::LevitationFrame& frame);

}  // namespace commission
