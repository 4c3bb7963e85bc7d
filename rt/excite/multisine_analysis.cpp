#include "rt/excite/multisine_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "rt/excite/multisine_tables.hpp"

namespace rt::excite {

namespace {

constexpr int kNoiseNeighbours = 8;   // detection lines that give a line's noise floor while shaping

double db(double ratio) { return ratio > 0.0 ? 10.0 * std::log10(ratio) : -999.0; }

}  // namespace

DistortionReport distortion_report(const DistortionLevels& l) {
  DistortionReport r;
  r.levels = l;
  if (l.blocks == 0) {
    r.summary = "no block measured";
    return r;
  }
  double worst_odd = 0.0, worst_even = 0.0;
  int worst_odd_c = 0, worst_even_c = 0;
  for (int c = 0; c < 4; ++c) {
    r.odd_db[c] = db(l.odd_m2[c] / l.excited_m2[c]);
    r.even_db[c] = db(l.even_m2[c] / l.excited_m2[c]);
    r.noise_db[c] = db(0.5 * (l.odd_noise_m2[c] + l.even_noise_m2[c]) / l.excited_m2[c]);
    const double odd = l.odd_noise_m2[c] > 0.0 ? l.odd_m2[c] / l.odd_noise_m2[c] : 0.0;
    const double even = l.even_noise_m2[c] > 0.0 ? l.even_m2[c] / l.even_noise_m2[c] : 0.0;
    r.odd_over_noise_db[c] = db(odd);
    r.even_over_noise_db[c] = db(even);
    if (l.odd_lines > 0 && odd > worst_odd) { worst_odd = odd; worst_odd_c = c; }
    if (l.even_lines > 0 && even > worst_even) { worst_even = even; worst_even_c = c; }
  }
  r.odd_shows = worst_odd > kDistortionShowsRatio;
  r.even_shows = worst_even > kDistortionShowsRatio;
  char text[320];
  if (!r.odd_shows && !r.even_shows) {
    std::snprintf(text, sizeof text,
                  "no nonlinear distortion above the noise: unexcited odd lines at most %.1f dB, even lines %.1f dB over "
                  "the noise (shows above %.0f dB)",
                  db(worst_odd), db(worst_even), db(kDistortionShowsRatio));
  } else {
    std::snprintf(text, sizeof text,
                  "nonlinear distortion shows: %s%s%s (odd lines %.1f dB over the noise on %s, %.1f dB below the response; "
                  "even lines %.1f dB over the noise on %s, %.1f dB below the response); the FRF is the best linear "
                  "approximation at this amplitude",
                  r.odd_shows ? "odd-order" : "", r.odd_shows && r.even_shows ? " and " : "", r.even_shows ? "even-order" : "",
                  db(worst_odd), kPositionChannelName[worst_odd_c], -r.odd_db[worst_odd_c], db(worst_even),
                  kPositionChannelName[worst_even_c], -r.even_db[worst_even_c]);
  }
  r.summary = text;
  return r;
}

MultisineAnalyser::MultisineAnalyser(Multisine& generator) : generator_(generator) {
  const MultisineSchedule& s = generator_.schedule();
  records_.resize(static_cast<std::size_t>(s.records_planned()));
  line_limited_.assign(s.excited.size(), false);
  design_tables(std::vector<double>(s.excited.size(), s.initial_amplitude_a));
}

void MultisineAnalyser::design_tables(const std::vector<double>& amplitudes) {
  const MultisineSchedule& s = generator_.schedule();
  const int bank = generator_.staging_bank();
  Bank& b = banks_[static_cast<std::size_t>(bank)];
  b.amplitude = amplitudes;
  for (int i = 0; i < kRadialInputCount; ++i) {
    // Each input and each new spectrum its own random start: four inputs with the same phases would
    // add up at the sensors.
    const std::uint64_t seed = s.phase_seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(commits_) * 4 + i;
    b.phase[i] = crest_factor_phases(s.excited, amplitudes, s.period_samples, seed);
    const std::span<double> table = generator_.staging_table(i);
    synthesise_period(s.excited, amplitudes, b.phase[i], table);
    crest_factors_[i] = crest_factor(table);
  }
  amplitudes_ = amplitudes;
  ++commits_;
  generator_.commit_tables();
}

std::vector<std::complex<double>> MultisineAnalyser::period_spectrum(std::uint32_t i, int channel, std::uint32_t period) const {
  const MultisineMeasurement& m = generator_.measurement(i);
  const std::size_t n = generator_.schedule().period_samples;
  const std::span<const float> rec = generator_.recorded(i, channel).subspan(period * n, n);
  std::vector<double> x(rec.begin(), rec.end());
  std::vector<std::complex<double>> spectrum = line_spectrum(x);
  // Window sample 0 is table index `first_index`: X_table(k) = X_window(k)·e^{−j2πk·first/N}.
  for (std::size_t k = 0; k < spectrum.size(); ++k)
    spectrum[k] *= std::polar(1.0, -2.0 * std::numbers::pi * static_cast<double>((k * m.first_index) % n) / static_cast<double>(n));
  return spectrum;
}

void MultisineAnalyser::shape(std::uint32_t i) {
  const MultisineSchedule& s = generator_.schedule();
  const MultisineMeasurement& m = generator_.measurement(i);
  const std::size_t lines = s.excited.size();
  std::array<std::vector<std::complex<double>>, kRecordedChannels> spectra;
  std::array<double, kRecordedChannels> dc{}, peak{};
  for (int c = 0; c < kRecordedChannels; ++c) {
    spectra[c] = period_spectrum(i, c, 0);
    const std::span<const float> x = generator_.recorded(i, c);
    double sum = 0.0;
    for (float v : x) {
      sum += v;
      peak[c] = std::max(peak[c], std::abs(static_cast<double>(v)));
    }
    dc[c] = std::abs(sum / static_cast<double>(x.size()));
  }
  // Noise floor of a line: the median response at the nearest detection lines (linear plant: noise).
  std::vector<std::uint32_t> detection = s.detection_odd;
  detection.insert(detection.end(), s.detection_even.begin(), s.detection_even.end());
  std::sort(detection.begin(), detection.end());
  const auto response_at = [&](std::uint32_t k) {
    double y = 0.0;
    for (int c = 0; c < 4; ++c) y = std::max(y, std::abs(spectra[c][k]));
    return y;
  };
  std::vector<double> next(lines);
  for (std::size_t l = 0; l < lines; ++l) {
    const std::uint32_t k = s.excited[l];
    const double played = m.scale * amplitudes_[l];
    double floor = 0.0;
    if (!detection.empty()) {
      auto it = std::lower_bound(detection.begin(), detection.end(), k);
      std::vector<double> near;
      auto lo = it, hi = it;
      while (static_cast<int>(near.size()) < kNoiseNeighbours && (lo != detection.begin() || hi != detection.end())) {
        const bool take_lo = lo != detection.begin() && (hi == detection.end() || k - *(lo - 1) <= *hi - k);
        near.push_back(response_at(take_lo ? *--lo : *hi++));
      }
      std::nth_element(near.begin(), near.begin() + near.size() / 2, near.end());
      floor = near[near.size() / 2];
    }
    const double y = std::max(response_at(k), 3.0 * floor);
    double u = 0.0;
    for (int c = 4; c < kRecordedChannels; ++c) u = std::max(u, std::abs(spectra[c][k]));
    double a = played * (y > 0.0 ? std::clamp(s.target_displacement_m / y, 0.125, 8.0) : 8.0);
    bool limited = false;
    if (u > 0.0 && a * u / played > s.current_amplitude_limit_a) {
      a = played * s.current_amplitude_limit_a / u;
      limited = true;
    }
    if (a > s.max_amplitude_a) { a = s.max_amplitude_a; limited = true; }
    if (a < s.min_amplitude_a) { a = s.min_amplitude_a; limited = true; }
    next[l] = a;
    line_limited_[l] = limited;
  }
  // The peaks grow with the rms of the lines (crest factor alike): keep them below peak_fraction of
  // the envelope, the levitation current and offsets staying as they are.
  double scale = 1.0;
  for (int c = 0; c < kRecordedChannels; ++c) {
    double before = 0.0, after = 0.0;
    for (std::size_t l = 0; l < lines; ++l) {
      const double p = std::norm(spectra[c][s.excited[l]]);
      const double r = next[l] / (m.scale * amplitudes_[l]);
      before += p;
      after += p * r * r;
    }
    if (before <= 0.0) continue;
    const double limit = (c < 4 ? s.envelope.displacement_limit_m : s.envelope.current_limit_a) * s.peak_fraction;
    const double induced = std::max(0.0, peak[c] - dc[c]) * std::sqrt(after / before);
    if (induced > 0.0 && dc[c] + induced > limit) scale = std::min(scale, std::max(0.0, limit - dc[c]) / induced);
  }
  if (scale < 1.0) {
    for (std::size_t l = 0; l < lines; ++l) {
      next[l] = std::max(s.min_amplitude_a, next[l] * scale);
      line_limited_[l] = true;
    }
  }
  ++shaping_done_;
  design_tables(next);
}

void MultisineAnalyser::analyse_block(std::uint32_t i) {
  const MultisineSchedule& s = generator_.schedule();
  const MultisineMeasurement& m = generator_.measurement(i);
  const std::size_t lines = s.excited.size();
  const std::uint32_t periods = m.periods;
  const Bank& bank = banks_[static_cast<std::size_t>(m.bank)];
  // Sums over the periods per channel and line: ΣX_p, Σ|X_p|².
  std::vector<std::uint32_t> all = s.excited;
  all.insert(all.end(), s.detection_odd.begin(), s.detection_odd.end());
  all.insert(all.end(), s.detection_even.begin(), s.detection_even.end());
  std::vector<std::array<std::complex<double>, kRecordedChannels>> sum(all.size());
  std::vector<std::array<double, kRecordedChannels>> power(all.size());
  for (int c = 0; c < kRecordedChannels; ++c)
    for (std::uint32_t p = 0; p < periods; ++p) {
      const auto x = period_spectrum(i, c, p);
      for (std::size_t l = 0; l < all.size(); ++l) {
        sum[l][c] += x[all[l]];
        power[l][c] += std::norm(x[all[l]]);
      }
    }
  const double pm = static_cast<double>(periods);
  const auto mean = [&](std::size_t l, int c) { return sum[l][c] / pm; };
  const auto variance = [&](std::size_t l, int c) {
    return std::max(0.0, power[l][c] - std::norm(sum[l][c]) / pm) / (pm * (pm - 1.0));
  };
  const auto coherence = [&](std::size_t l, int c) {
    return power[l][c] > 0.0 ? std::norm(sum[l][c]) / (pm * power[l][c]) : 0.0;
  };

  const int label = m.block % kRadialInputCount;
  std::uint32_t out = published_.load(std::memory_order_relaxed);
  for (std::size_t l = 0; l < lines && out < records_.size(); ++l, ++out) {
    PointRecord& r = records_[out];
    r = PointRecord{};
    r.input = static_cast<ExcitationInput>(label);
    r.point_index = static_cast<std::uint16_t>(l);
    r.experiment = static_cast<std::uint8_t>(m.block);
    r.frequency_hz = s.frequency_hz(s.excited[l]);
    r.amplitude_a = m.scale * bank.amplitude[l];
    r.adaptations = static_cast<std::uint8_t>(shaping_done_);
    r.backoffs = m.backoffs;
    r.amplitude_limited = line_limited_[l] || m.backoffs > 0;
    r.peak_displacement_m = m.peak_displacement_m;
    r.peak_current_a = m.peak_current_a;
    r.end_sample = m.end_sample;
    for (int c = 0; c < kRadialInputCount; ++c) {
      r.lock_in.mean[ch_x_d + c] = mean(l, c);
      r.lock_in.mean[ch_i_x_d + c] = mean(l, c + 4);
      r.lock_in.coherence[ch_x_d + c] = coherence(l, c);
      r.lock_in.coherence[ch_i_x_d + c] = coherence(l, c + 4);
      r.lock_in.variance[ch_x_d + c] = variance(l, c);
      r.lock_in.variance[ch_i_x_d + c] = variance(l, c + 4);
      r.excitation[c] = m.scale * block_sign(c, m.block) * std::polar(bank.amplitude[l], bank.phase[c][l]);
    }
    r.lock_in.mean[ch_excitation] = r.excitation[label];
    r.lock_in.coherence[ch_excitation] = 1.0;
    r.lock_in.blocks = periods;
    r.lock_in.samples_per_block = s.period_samples;
  }
  published_.store(out, std::memory_order_release);

  // Detection lines of this block.
  const std::size_t odd_begin = lines, even_begin = lines + s.detection_odd.size();
  for (int c = 0; c < 4; ++c) {
    double exc = 0.0, odd = 0.0, even = 0.0, odd_n = 0.0, even_n = 0.0;
    for (std::size_t l = 0; l < lines; ++l) exc += std::norm(mean(l, c));
    for (std::size_t l = odd_begin; l < even_begin; ++l) {
      odd += std::norm(mean(l, c));
      odd_n += variance(l, c);
    }
    for (std::size_t l = even_begin; l < all.size(); ++l) {
      even += std::norm(mean(l, c));
      even_n += variance(l, c);
    }
    const double b = levels_.blocks, b1 = b + 1.0;
    const auto running = [&](double& avg, double total, std::size_t count) {
      if (count > 0) avg = (avg * b + total / static_cast<double>(count)) / b1;
    };
    running(levels_.excited_m2[c], exc, lines);
    running(levels_.odd_m2[c], odd, s.detection_odd.size());
    running(levels_.odd_noise_m2[c], odd_n, s.detection_odd.size());
    running(levels_.even_m2[c], even, s.detection_even.size());
    running(levels_.even_noise_m2[c], even_n, s.detection_even.size());
  }
  levels_.odd_lines = static_cast<int>(s.detection_odd.size());
  levels_.even_lines = static_cast<int>(s.detection_even.size());
  ++levels_.blocks;
}

int MultisineAnalyser::service() {
  int handled = 0;
  const std::uint32_t done = generator_.measurements_done();
  while (next_measurement_ < done) {
    const MultisineMeasurement& m = generator_.measurement(next_measurement_);
    if (m.block < 0)
      shape(next_measurement_);
    else
      analyse_block(next_measurement_);
    ++next_measurement_;
    ++handled;
  }
  return handled;
}

}  // namespace rt::excite
