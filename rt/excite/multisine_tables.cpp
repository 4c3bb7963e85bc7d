#include "rt/excite/multisine_tables.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <unsupported/Eigen/FFT>

namespace rt::excite {

namespace {

/// splitmix64: the same random phases on every platform (the standard distributions are not).
std::uint64_t next_random(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// One FFT object per thread: it keeps its plans (twiddle factors) per length between calls.
Eigen::FFT<double>& fft_engine() {
  thread_local Eigen::FFT<double> fft;
  return fft;
}

void check_lines(const std::vector<std::uint32_t>& harmonics, const std::vector<double>& amplitudes, std::size_t n) {
  if (harmonics.size() != amplitudes.size()) throw std::invalid_argument("multisine: one amplitude per line");
  for (std::uint32_t k : harmonics)
    if (k == 0 || 2 * static_cast<std::size_t>(k) >= n) throw std::invalid_argument("multisine: a line outside (0, N/2)");
}

}  // namespace

void synthesise_period(const std::vector<std::uint32_t>& harmonics, const std::vector<double>& amplitudes,
                       const std::vector<double>& phases, std::span<double> out) {
  const std::size_t n = out.size();
  check_lines(harmonics, amplitudes, n);
  // x[n] = (1/N)·Σ X[k]·e^{j2πkn/N} with X[k] = N·a/2·e^{jφ} and its mirror X[N−k] = conj(X[k]).
  std::vector<std::complex<double>> spectrum(n, {0.0, 0.0});
  for (std::size_t l = 0; l < harmonics.size(); ++l) {
    const std::complex<double> c = std::polar(0.5 * static_cast<double>(n) * amplitudes[l], phases[l]);
    spectrum[harmonics[l]] += c;
    spectrum[n - harmonics[l]] += std::conj(c);
  }
  std::vector<std::complex<double>> time;
  fft_engine().inv(time, spectrum);
  for (std::size_t i = 0; i < n; ++i) out[i] = time[i].real();
}

std::vector<std::complex<double>> line_spectrum(std::span<const double> period) {
  const std::size_t n = period.size();
  std::vector<double> x(period.begin(), period.end());
  std::vector<std::complex<double>> spectrum;
  fft_engine().fwd(spectrum, x);
  spectrum.resize(n / 2 + 1);
  const double scale = 2.0 / static_cast<double>(n);
  for (auto& c : spectrum) c *= scale;
  return spectrum;
}

double crest_factor(std::span<const double> x) {
  double peak = 0.0, power = 0.0;
  for (double v : x) {
    peak = std::max(peak, std::abs(v));
    power += v * v;
  }
  if (power <= 0.0) return 0.0;
  return peak / std::sqrt(power / static_cast<double>(x.size()));
}

std::vector<double> crest_factor_phases(const std::vector<std::uint32_t>& harmonics, const std::vector<double>& amplitudes,
                                        std::uint32_t period_samples, std::uint64_t seed, int iterations, int starts) {
  check_lines(harmonics, amplitudes, period_samples);
  std::vector<double> phases(harmonics.size()), best(harmonics.size()), x(period_samples);
  double best_cf = std::numeric_limits<double>::infinity();
  std::uint64_t state = seed;
  for (int start = 0; start < std::max(1, starts); ++start) {
    for (double& p : phases) p = 2.0 * std::numbers::pi * static_cast<double>(next_random(state) >> 11) * 0x1.0p-53;
    for (int it = 0; it <= iterations; ++it) {
      synthesise_period(harmonics, amplitudes, phases, x);
      const double cf = crest_factor(x);
      if (cf < best_cf) {
        best_cf = cf;
        best = phases;
      }
      if (it == iterations) break;
      double power = 0.0;
      for (double v : x) power += v * v;
      const double clip = std::sqrt(power / static_cast<double>(x.size()));   // clip at the rms
      for (double& v : x) v = std::clamp(v, -clip, clip);
      const std::vector<std::complex<double>> s = line_spectrum(x);
      for (std::size_t l = 0; l < harmonics.size(); ++l)
        if (std::abs(s[harmonics[l]]) > 0.0) phases[l] = std::arg(s[harmonics[l]]);
    }
  }
  return best;
}

}  // namespace rt::excite
