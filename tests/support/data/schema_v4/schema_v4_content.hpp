#pragma once
// Content of the schema-version-4 fixture database (schema_v4.sqlite): written by
// make_schema_v4_fixture.cpp against the store of the last version-4 release, and checked by
// test_migration.cpp against the current store. Uses only store calls that both versions have,
// and a generator of its own (no std:: distributions), so both builds produce the same values.

#include "db/store.hpp"

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace db_fixture {

inline constexpr std::int64_t kT0 = 1'750'000'000'000'000'000;
inline constexpr double kRateHz = 20000.0;
inline constexpr std::int64_t kPeriodNs = 50000;
inline constexpr std::int64_t kSamples = 6000;        // per recorded run
inline constexpr std::int64_t kChunkSamples = 2000;
inline constexpr std::size_t kChannels = 4;

// SplitMix64: a fixed sequence on every platform.
inline std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Value of channel c at sample n of run `run`: a position in nm on a 15 nm grid, a current in
// mA, a controller output (continuous), a cycle counter.
inline float value(int run, std::size_t c, std::int64_t n) {
  const std::uint64_t r = mix(static_cast<std::uint64_t>(run) * 1'000'003u + c * 7'919u + static_cast<std::uint64_t>(n));
  const double u = static_cast<double>(r >> 11) * 0x1.0p-53 - 0.5;  // uniform in [-0.5, 0.5)
  const double t = static_cast<double>(n) / kRateHz;
  switch (c) {
    case 0: return static_cast<float>(static_cast<double>(15 * std::lround((10e-6 * std::sin(6.28 * 20 * t) + 0.4e-6 * u) / 15e-9)) * 1e-9);
    case 1: return static_cast<float>(static_cast<double>(std::lround((0.9 + 0.1 * u) * 1e3)) * 1e-3);
    case 2: return static_cast<float>(0.9 + 0.2 * std::sin(6.28 * 20 * t) + 0.01 * u);
    default: return static_cast<float>(500'000 + n);
  }
}

inline std::vector<db::ChannelSpec> channels() {
  return {{"x_d_m", "m"}, {"i_meas_d_d_a", "A"}, {"i_ref_d_d_a", "A"}, {"cycle", ""}};
}

inline db::ChunkInput chunk(int run, std::int64_t first, std::int64_t count, std::int64_t t0) {
  db::ChunkInput ch;
  ch.first_sample = first;
  ch.count = count;
  ch.t0_ns = t0 + first * kPeriodNs;
  for (std::size_t c = 0; c < kChannels; ++c)
    for (std::int64_t k = 0; k < count; ++k) ch.data.push_back(value(run, c, first + k));
  return ch;
}

/// Start time of recorded run number `run` (1, 2, 3).
inline std::int64_t run_start(int run) { return kT0 + run * 10'000'000'000ll; }

}  // namespace db_fixture
