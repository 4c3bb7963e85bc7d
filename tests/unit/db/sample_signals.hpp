#pragma once
// Signals and recording helpers shared by the store's sample tests.

#include "db/store.hpp"

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace db_test {

inline constexpr double kRate = 20000.0;
inline constexpr std::int64_t kPeriodNs = 50000;  // 1e9 / 20 kHz, exact
inline constexpr std::int64_t kT0 = 1'700'000'000'000'000'000;

inline db::RunStart recording(std::size_t channels, const std::string& kind = "recording",
                              std::int64_t started_ns = kT0) {
  db::RunStart s;
  s.kind = kind;
  s.software_version = "test";
  s.sample_rate_hz = kRate;
  s.started_ns = started_ns;
  s.config = {{"loop_period_s", 5e-5}};
  for (std::size_t c = 0; c < channels; ++c) {
    s.channels.push_back({"ch" + std::to_string(c), c % 2 == 0 ? "m" : "A"});
  }
  return s;
}

// All samples of a run, planar per channel: signal[c][n].
struct Signal {
  std::vector<std::vector<float>> values;
};

// Sines of 50 Hz with Gaussian noise: continuous float32, nothing an integer grid reproduces.
inline Signal make_signal(std::size_t channels, std::int64_t samples, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 1e-6f);
  Signal s;
  s.values.assign(channels, std::vector<float>(static_cast<std::size_t>(samples)));
  for (std::size_t c = 0; c < channels; ++c) {
    for (std::int64_t n = 0; n < samples; ++n) {
      s.values[c][static_cast<std::size_t>(n)] =
          static_cast<float>(1e-4 * std::sin(2 * M_PI * 50.0 * static_cast<double>(n) / kRate +
                                             static_cast<double>(c))) +
          noise(rng);
    }
  }
  return s;
}

// Channels shaped like the rig's: a position in nm on a 15 nm ADC grid, a current in mA, a
// controller output (continuous float), a constant reference and a cycle counter.
inline Signal make_rig_signal(std::int64_t samples, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  Signal s;
  s.values.assign(5, std::vector<float>(static_cast<std::size_t>(samples)));
  for (std::int64_t n = 0; n < samples; ++n) {
    const auto k = static_cast<std::size_t>(n);
    const double t = static_cast<double>(n) / kRate;
    const double x = 20e-6 * std::sin(2 * M_PI * 30.0 * t) + 0.2e-6 * noise(rng);
    s.values[0][k] = static_cast<float>(static_cast<double>(15 * std::lround(x / 15e-9)) * 1e-9);
    s.values[1][k] = static_cast<float>(static_cast<double>(std::lround((0.8 + 0.05 * noise(rng)) * 1e3)) * 1e-3);
    s.values[2][k] = static_cast<float>(0.8 + 0.3 * std::sin(2 * M_PI * 30.0 * t) + 0.01 * noise(rng));
    s.values[3][k] = 1.5e-6f;
    s.values[4][k] = static_cast<float>(1'000'000 + n);
  }
  return s;
}

inline db::ChunkInput chunk_of(const Signal& s, std::int64_t first, std::int64_t count,
                               std::int64_t t0_ns) {
  db::ChunkInput c;
  c.first_sample = first;
  c.count = count;
  c.t0_ns = t0_ns;
  for (const auto& ch : s.values) {
    c.data.insert(c.data.end(), ch.begin() + first, ch.begin() + first + count);
  }
  return c;
}

// Appends the whole signal as contiguous chunks; returns the run id.
inline std::int64_t record(db::Store& store, const Signal& s, std::int64_t chunk_samples,
                           const std::string& kind = "recording", std::int64_t started_ns = kT0,
                           const std::string& record_mode = "full") {
  auto start = recording(s.values.size(), kind, started_ns);
  start.record_mode = record_mode;
  const auto run = store.begin_run(start);
  const auto n = static_cast<std::int64_t>(s.values[0].size());
  for (std::int64_t first = 0; first < n; first += chunk_samples) {
    store.append_chunk(run.id, chunk_of(s, first, std::min(chunk_samples, n - first),
                                        started_ns + first * kPeriodNs));
  }
  store.flush();
  return run.id;
}

inline bool bit_equal(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

}  // namespace db_test
