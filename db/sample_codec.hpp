#pragma once
/// @file
/// Sample chunk encoding: planar little-endian IEEE-754 float32 (channel 0's samples, then
/// channel 1's, ...), and the per-channel min/max BLOB (float32 pairs min_0, max_0, min_1, ...).
/// The host is required to be little-endian, so encoding is a plain copy.

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <vector>

namespace db::codec {

static_assert(std::endian::native == std::endian::little,
              "sample BLOBs are little-endian float32; add byte swapping for this host");
static_assert(sizeof(float) == 4 && std::numeric_limits<float>::is_iec559);

inline std::span<const std::byte> as_bytes(std::span<const float> values) {
  return std::as_bytes(values);
}

inline void decode(std::span<const std::byte> bytes, std::span<float> out) {
  std::memcpy(out.data(), bytes.data(), out.size() * sizeof(float));
}

/// Per-channel min/max of a planar block: result[2c] = min, result[2c+1] = max.
inline std::vector<float> min_max(std::span<const float> planar, std::size_t channels,
                                  std::size_t count) {
  std::vector<float> mm(2 * channels);
  for (std::size_t c = 0; c < channels; ++c) {
    const float* p = planar.data() + c * count;
    float lo = p[0];
    float hi = p[0];
    for (std::size_t k = 1; k < count; ++k) {
      lo = p[k] < lo ? p[k] : lo;
      hi = p[k] > hi ? p[k] : hi;
    }
    mm[2 * c] = lo;
    mm[2 * c + 1] = hi;
  }
  return mm;
}

/// Index of the first non-finite value, or planar.size() if all are finite.
inline std::size_t first_non_finite(std::span<const float> planar) {
  for (std::size_t i = 0; i < planar.size(); ++i) {
    if (!std::isfinite(planar[i])) return i;
  }
  return planar.size();
}

/// Time of sample k of a chunk starting at t0_ns, at period_ns = 1e9 / rate.
inline std::int64_t sample_time_ns(std::int64_t t0_ns, std::int64_t k, double period_ns) {
  return t0_ns + std::llround(static_cast<double>(k) * period_ns);
}

}  // namespace db::codec
