// The compact chunk codec: every float32 comes back bit for bit, whatever its channel looks like;
// the rig's integers are found as integers; a damaged BLOB is an error, never a crash.
#include "db/chunk_codec.hpp"

#include "db/errors.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

namespace {

using db::codec::ChannelCoding;
using db::codec::ChannelReport;

std::vector<float> round_trip(const std::vector<float>& planar, std::size_t channels,
                              std::vector<ChannelReport>* report = nullptr) {
  const std::size_t count = planar.size() / channels;
  const auto bytes = db::codec::encode_compact(planar, channels, count, report);
  std::vector<float> back(planar.size(), -1.0f);
  db::codec::decode_compact(bytes, channels, count, back);
  return back;
}

void expect_bit_exact(const std::vector<float>& a, const std::vector<float>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(std::bit_cast<std::uint32_t>(a[i]), std::bit_cast<std::uint32_t>(b[i])) << "value " << i;
  }
}

// A float32 from arbitrary bits, made finite by clearing the exponent's top bit when needed.
float finite_from_bits(std::uint32_t bits) {
  float f = std::bit_cast<float>(bits);
  if (!std::isfinite(f)) f = std::bit_cast<float>(bits & 0xBFFF'FFFFu);
  return f;
}

TEST(ChunkCodec, ArbitraryFiniteFloatsRoundTripBitExact) {
  std::mt19937 rng(42);
  for (const std::size_t count : {1u, 2u, 3u, 17u, 2000u}) {
    std::vector<float> v(3 * count);
    for (auto& x : v) x = finite_from_bits(static_cast<std::uint32_t>(rng()));
    std::vector<ChannelReport> report;
    expect_bit_exact(v, round_trip(v, 3, &report));
  }
}

TEST(ChunkCodec, SpecialValuesRoundTripBitExact) {
  const float denorm = std::numeric_limits<float>::denorm_min();
  const std::vector<float> v = {0.0f, -0.0f, denorm, -denorm, std::numeric_limits<float>::max(),
                                std::numeric_limits<float>::lowest(), 1e30f, -1e-30f, 16777217.0f,
                                1.0f, -1.0f, 0.0f};
  expect_bit_exact(v, round_trip(v, 1));
  // -0.0 in an otherwise integer channel: no integer gives -0.0, so the channel keeps its bits.
  std::vector<float> counts = {3.0f, 4.0f, -0.0f, 5.0f};
  std::vector<ChannelReport> report;
  expect_bit_exact(counts, round_trip(counts, 1, &report));
  EXPECT_EQ(report[0].coding, ChannelCoding::float_bits);
}

TEST(ChunkCodec, TheRigsIntegersAreStoredAsIntegers) {
  // Channels as the bus delivers them: nm on a 15 nm ADC grid, mA, encoder counts, a cycle
  // counter, a state byte, and a continuous float (a controller output).
  constexpr std::size_t n = 2000;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 13.0);
  std::vector<float> v(7 * n);
  const double two_pi_per_count = 2.0 * 3.14159265358979323846 / 65536;
  for (std::size_t k = 0; k < n; ++k) {
    const auto adc = static_cast<std::int32_t>(std::lround(noise(rng))) + 20;
    v[0 * n + k] = static_cast<float>(static_cast<double>(15 * adc) * 1e-9);
    v[1 * n + k] = static_cast<float>(static_cast<double>(1500 + static_cast<int>(k % 50)) * 1e-3);
    v[2 * n + k] = static_cast<float>(static_cast<double>((40000 + 37 * k) % 65536) * two_pi_per_count);
    v[3 * n + k] = static_cast<float>(static_cast<double>(123456 + k));
    v[4 * n + k] = 4.0f;
    v[5 * n + k] = static_cast<float>(0.3 * std::sin(0.01 * static_cast<double>(k)) + 1e-4 * noise(rng));
    // A continuous current near 2 A: every such float is some multiple of 1e-9 (the grid is finer
    // than the float), which must not pass for integers.
    v[6 * n + k] = static_cast<float>(1.97 + 1e-3 * noise(rng));
  }
  std::vector<ChannelReport> r;
  expect_bit_exact(v, round_trip(v, 7, &r));
  EXPECT_EQ(r[0].coding, ChannelCoding::scaled_integer);
  EXPECT_EQ(db::codec::kScales[r[0].scale_id], 1e-9);
  EXPECT_EQ(r[0].width, 1) << "the 15 nm grid is divided out: residuals of +-40 steps fit a byte";
  EXPECT_EQ(r[1].coding, ChannelCoding::scaled_integer);
  EXPECT_EQ(db::codec::kScales[r[1].scale_id], 1e-3);
  EXPECT_EQ(r[2].coding, ChannelCoding::scaled_integer);
  EXPECT_EQ(db::codec::kScales[r[2].scale_id], two_pi_per_count);
  EXPECT_EQ(r[3].coding, ChannelCoding::scaled_integer);
  EXPECT_EQ(r[3].order, 2);
  EXPECT_EQ(r[3].width, 0) << "a counter's second differences are all 0";
  EXPECT_EQ(r[4].coding, ChannelCoding::constant);
  EXPECT_EQ(r[4].bytes, 5u);
  EXPECT_EQ(r[5].coding, ChannelCoding::float_bits);
  EXPECT_GE(r[5].order, 1) << "a smooth signal is predicted from its previous values";
  EXPECT_EQ(r[6].coding, ChannelCoding::float_bits);
  EXPECT_LT(r[6].bytes, 3 * n) << "13 mA of noise is ~2^16 float steps at 2 A: under 3 bytes a sample";
  // The counter and the constant cost next to nothing; the noisy position about a byte a sample.
  EXPECT_LT(r[3].bytes, 100u);
  EXPECT_LT(r[0].bytes, n);
}

TEST(ChunkCodec, LinearRampNeedsNoResidualBytes) {
  std::vector<float> v(1000);
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = static_cast<float>(7 + 3 * static_cast<int>(k));
  std::vector<ChannelReport> r;
  expect_bit_exact(v, round_trip(v, 1, &r));
  EXPECT_EQ(r[0].coding, ChannelCoding::scaled_integer);
  EXPECT_EQ(r[0].width, 0) << "second differences of a ramp are zero";
}

TEST(ChunkCodec, ExtremeIntegersWrapAndComeBack) {
  // Integer-valued floats up to 2^53 with alternating signs: residuals wrap around int64.
  std::vector<float> v;
  for (int k = 0; k < 64; ++k) v.push_back((k % 2 ? -1.0f : 1.0f) * std::ldexp(1.0f, 52 - (k % 40)));
  expect_bit_exact(v, round_trip(v, 1));
}

TEST(ChunkCodec, OneChannelDecodesFromItsSegmentAlone) {
  constexpr std::size_t n = 500, channels = 4;
  std::vector<float> v(channels * n);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>(std::cos(0.001 * static_cast<double>(i * i)));
  const auto bytes = db::codec::encode_compact(v, channels, n);
  const std::size_t hb = db::codec::compact_header_bytes(channels);
  for (std::size_t c = 0; c < channels; ++c) {
    const auto [b, e] = db::codec::compact_segment(std::span(bytes).first(hb), channels, n, bytes.size(), c);
    // Only the segment's bytes are handed over: the decoder needs nothing else.
    std::vector<std::byte> segment(bytes.begin() + static_cast<std::ptrdiff_t>(b), bytes.begin() + static_cast<std::ptrdiff_t>(e));
    std::vector<float> out(n);
    db::codec::decode_segment(segment, out);
    expect_bit_exact(std::vector<float>(v.begin() + static_cast<std::ptrdiff_t>(c * n),
                                        v.begin() + static_cast<std::ptrdiff_t>((c + 1) * n)),
                     out);
  }
}

TEST(ChunkCodec, WrongShapeAndDamagedBytesAreStorageErrors) {
  std::vector<float> v(2 * 300);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  for (auto& x : v) x = noise(rng);
  const auto good = db::codec::encode_compact(v, 2, 300);
  std::vector<float> out(v.size());
  EXPECT_THROW(db::codec::decode_compact(good, 3, 200, std::span(out).first(600)), db::StorageError);
  EXPECT_THROW(db::codec::decode_compact(std::span(good).first(good.size() - 1), 2, 300, out), db::StorageError);
  EXPECT_THROW(db::codec::decode_compact(std::span(good).first(5), 2, 300, out), db::StorageError);
  // Any single damaged byte either decodes to something or throws StorageError; never a crash
  // (the sanitizer build runs this too).
  for (std::size_t i = 0; i < good.size(); ++i) {
    auto bad = good;
    bad[i] ^= std::byte{0x5A};
    try {
      db::codec::decode_compact(bad, 2, 300, out);
    } catch (const db::StorageError&) {
    }
  }
}

TEST(ChunkCodec, RefusesAShapeThatDoesNotMatchTheData) {
  std::vector<float> v(10, 1.0f);
  EXPECT_THROW(db::codec::encode_compact(v, 3, 3), db::InvalidArgument);
  EXPECT_THROW(db::codec::encode_compact(v, 0, 10), db::InvalidArgument);
}

}  // namespace
