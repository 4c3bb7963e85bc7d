#pragma once
/// @file
/// Min/max summaries of samples (internal to db/): buckets of consecutive samples with, per
/// channel, the min and the max of the bucket. A decimated recording stores them instead of its
/// samples; every run whose finer data goes (evicted, deleted) keeps a permanent summary of at
/// most about kSummaryMaxBuckets buckets, so its traces still plot.
///
/// Encoding of one row's `buckets` BLOB (little-endian, varints LEB128):
///   u8 format (=1), varint buckets B, varint channels C,
///   per bucket: varint gap (samples since the previous bucket's end; the first bucket: its
///               first sample index), varint count, varint zigzag(t0 - previous t_end; the
///               first bucket: t0),
///               varint (t_end - t0),
///   then a compact chunk (chunk_codec.hpp) of 2C channels x B samples: min_0, max_0, min_1, ...

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace db::summary {

/// Buckets of a permanent summary per run (about: buckets never straddle two stored rows).
inline constexpr std::int64_t kSummaryMaxBuckets = 2048;
/// Buckets per stored summary row.
inline constexpr std::size_t kRowBuckets = 256;

/// A sequence of buckets; min/max are planar: min[c * size() + b].
struct Buckets {
  std::size_t channels{0};
  std::vector<std::int64_t> first_sample;  ///< index in the run of the bucket's first sample
  std::vector<std::int64_t> count;         ///< samples in the bucket (> 0)
  std::vector<std::int64_t> t0_ns;         ///< time of its first sample
  std::vector<std::int64_t> t_end_ns;      ///< time of its last sample
  std::vector<float> min, max;

  std::size_t size() const { return count.size(); }
  float min_of(std::size_t c, std::size_t b) const { return min[c * size() + b]; }
  float max_of(std::size_t c, std::size_t b) const { return max[c * size() + b]; }
};

/// Builds buckets over a planar block (count samples x channels) starting at run sample index
/// `first_sample` and time `t0_ns`. Bucket edges lie at multiples of `bucket_samples` of the run's
/// sample index, so consecutive blocks give the same edges as one long block would.
Buckets from_block(std::span<const float> planar, std::size_t channels, std::int64_t count,
                   std::int64_t first_sample, std::int64_t t0_ns, double period_ns,
                   std::int64_t bucket_samples);

/// Appends the buckets of `from` to `to` (same channel count; `to` may be empty).
void concat(Buckets& to, const Buckets& from);

/// Merges consecutive groups of `group` buckets into one each (min of mins, max of maxes).
Buckets merge(const Buckets& in, std::size_t group);

/// Buckets [begin, end) of `in`.
Buckets slice(const Buckets& in, std::size_t begin, std::size_t end);

/// Widest bucket's time span t_end - t0, ns.
std::int64_t widest_ns(const Buckets& b);

std::vector<std::byte> encode(const Buckets& b);
/// Throws db::StorageError if the BLOB is malformed or has another channel count.
Buckets decode(std::span<const std::byte> bytes, std::size_t channels);

}  // namespace db::summary
