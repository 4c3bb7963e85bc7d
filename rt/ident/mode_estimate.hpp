#pragma once
/// @file
/// First flexible mode from the measured FRF (non-parametric peak search, then a local rational fit).
///
/// 1. Rigid trend removal: the rigid rotor's plant falls as 1/ω² above its unstable poles, so
///    r(f) = Σ_i |G_ii(f)|·(2πf)² is flat there and peaks at the bending mode. The largest local
///    maximum of r above `search_from_hz` gives the coarse frequency.
/// 2. Levy's linear least squares on the diagonal element with the largest peak, over the points
///    within ±`band_fraction` of it: G(s)·(s² + a₁s + a₀) ≈ b₂s² + b₁s + b₀ (s = jω; the numerator of
///    degree 2 carries the residue and the locally constant rigid background), solved for
///    (a₀, a₁, b₀, b₁, b₂) from real and imaginary parts. ω_n = √a₀, ζ = a₁/(2ω_n).
///    Needs ≥ 3 points in the band (5 unknowns, 2 equations per point).

#include <optional>
#include <string>
#include <vector>

#include "rt/ident/frf.hpp"

namespace rt::ident {

struct ModeEstimate {
  bool found = false;
  double frequency_hz = 0.0;
  double damping_ratio = 0.0;
  double coarse_frequency_hz = 0.0;   ///< step 1
  int element = -1;                   ///< diagonal element used (0..3)
  int points_used = 0;
  std::string note;                   ///< why not found / what limited it
};

ModeEstimate estimate_first_mode(const std::vector<FrfPoint>& frf, double search_from_hz = 150.0,
                                 double band_fraction = 0.08);

}  // namespace rt::ident

namespace rt::ident {
/// A dense band for a second pass around a coarse mode estimate: `count` points evenly spaced in
/// [centre·(1 − fraction), centre·(1 + fraction)].
std::vector<double> refinement_frequencies(double centre_hz, double fraction = 0.06, int count = 17);
}  // namespace rt::ident
