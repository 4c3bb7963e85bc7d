#pragma once
/// @file
/// Deterministic, allocation-free noise for the twin: xoshiro256** seeded through splitmix64
/// (same seed → bit-identical sequence on every platform, unlike std::normal_distribution whose
/// algorithm is implementation-defined).
///
/// `gaussian()` is the Irwin–Hall sum of four 16-bit uniforms taken from one 64-bit draw, scaled
/// to unit variance: (Σu − 2)·√3. It is approximately normal (bounded at ±2√3 σ, kurtosis 2.7),
/// costs one generator call, and is what sensor and current noise need.

#include <cstdint>

namespace rt::twin {

class NoiseSource {
 public:
  explicit NoiseSource(std::uint64_t seed = 1) { reseed(seed); }

  void reseed(std::uint64_t seed) {
    std::uint64_t x = seed;
    for (auto& s : state_) s = splitmix64(x);
  }

  /// Next raw 64-bit value (xoshiro256**).
  std::uint64_t next() {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

  /// Zero-mean, unit-variance, approximately Gaussian sample (see file comment).
  double gaussian() {
    const std::uint64_t r = next();
    double sum = 0.0;
    for (int k = 0; k < 4; ++k) sum += (static_cast<double>((r >> (16 * k)) & 0xFFFFu) + 0.5) / 65536.0;
    return (sum - 2.0) * 1.7320508075688772;
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t splitmix64(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  std::uint64_t state_[4]{};
};

}  // namespace rt::twin
