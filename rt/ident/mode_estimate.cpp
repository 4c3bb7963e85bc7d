#include "rt/ident/mode_estimate.hpp"

#include <cmath>
#include <numbers>

#include <Eigen/QR>

namespace rt::ident {

ModeEstimate estimate_first_mode(const std::vector<FrfPoint>& frf, double search_from_hz, double band_fraction) {
  ModeEstimate est;
  const std::size_t n = frf.size();
  if (n < 3) {
    est.note = "fewer than 3 FRF points";
    return est;
  }
  std::vector<double> trend(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const double w = 2.0 * std::numbers::pi * frf[k].frequency_hz;
    for (int i = 0; i < 4; ++i) trend[k] += std::abs(frf[k].plant(i, i)) * w * w;
  }
  std::size_t best = n;
  for (std::size_t k = 1; k + 1 < n; ++k) {
    if (frf[k].frequency_hz < search_from_hz) continue;
    if (trend[k] > trend[k - 1] && trend[k] >= trend[k + 1] && (best == n || trend[k] > trend[best])) best = k;
  }
  if (best == n) {
    est.note = "no resonance peak above search_from_hz";
    return est;
  }
  est.coarse_frequency_hz = frf[best].frequency_hz;
  double peak = -1.0;
  for (int i = 0; i < 4; ++i) {
    const double v = std::abs(frf[best].plant(i, i));
    if (v > peak) {
      peak = v;
      est.element = i;
    }
  }
  std::vector<std::size_t> band;
  for (std::size_t k = 0; k < n; ++k)
    if (std::abs(frf[k].frequency_hz - est.coarse_frequency_hz) <= band_fraction * est.coarse_frequency_hz) band.push_back(k);
  est.points_used = static_cast<int>(band.size());
  if (band.size() < 3) {
    est.note = "fewer than 3 points around the peak: add a dense band (extra_frequencies_hz)";
    est.frequency_hz = est.coarse_frequency_hz;
    return est;
  }
  // Unknowns [a0, a1, b0, b1, b2], scaled by ω_c so the columns are O(1).
  const double wc = 2.0 * std::numbers::pi * est.coarse_frequency_hz;
  Eigen::MatrixXd a(2 * band.size(), 5);
  Eigen::VectorXd rhs(2 * band.size());
  double g_scale = 0.0;
  for (std::size_t k : band) g_scale = std::max(g_scale, std::abs(frf[k].plant(est.element, est.element)));
  for (std::size_t r = 0; r < band.size(); ++r) {
    const std::complex<double> s(0.0, 2.0 * std::numbers::pi * frf[band[r]].frequency_hz / wc);
    const std::complex<double> g = frf[band[r]].plant(est.element, est.element) / g_scale;
    // g·a0 + g·s·a1 − b0 − s·b1 − s²·b2 = −g·s²
    const std::complex<double> cols[5] = {g, g * s, -1.0, -s, -s * s};
    const std::complex<double> y = -g * s * s;
    for (int c = 0; c < 5; ++c) {
      a(2 * r, c) = cols[c].real();
      a(2 * r + 1, c) = cols[c].imag();
    }
    rhs(2 * r) = y.real();
    rhs(2 * r + 1) = y.imag();
  }
  const Eigen::VectorXd x = a.colPivHouseholderQr().solve(rhs);
  if (!(x(0) > 0.0)) {
    est.note = "rational fit gave no oscillatory pole";
    est.frequency_hz = est.coarse_frequency_hz;
    return est;
  }
  const double wn = std::sqrt(x(0)) * wc;
  est.frequency_hz = wn / (2.0 * std::numbers::pi);
  est.damping_ratio = x(1) * wc / (2.0 * wn);
  est.found = std::isfinite(est.frequency_hz) && est.damping_ratio > 0.0 && est.damping_ratio < 1.0;
  if (!est.found) est.note = "rational fit gave a damping ratio outside (0, 1)";
  return est;
}

}  // namespace rt::ident

namespace rt::ident {
std::vector<double> refinement_frequencies(double centre_hz, double fraction, int count) {
  std::vector<double> f;
  if (!(centre_hz > 0.0) || !(fraction > 0.0) || count < 2) return f;
  for (int i = 0; i < count; ++i) f.push_back(centre_hz * (1.0 - fraction + 2.0 * fraction * i / (count - 1)));
  return f;
}
}  // namespace rt::ident
