// Min/max bucket summaries: built from samples or from finer buckets, and their BLOB form.
#include "db/sample_summary.hpp"

#include "db/chunk_codec.hpp"
#include "db/errors.hpp"
#include "db/sample_codec.hpp"
#include "db/varint.hpp"

#include <algorithm>
#include <string>

namespace db::summary {
namespace {

constexpr std::uint8_t kSummaryFormat = 1;

[[noreturn]] void corrupt_summary(const std::string& what) {
  throw StorageError("sample summary is corrupt: " + what);
}

std::uint64_t get_uvarint(std::span<const std::byte> in, std::size_t& pos) {
  std::uint64_t v = 0;
  if (!codec::get_varint(in, pos, v)) corrupt_summary("ends inside a number");
  return v;
}

// Planar min/max over `channels`, rebuilt once all buckets are known.
struct Accumulator {
  std::size_t channels;
  std::vector<float> lo, hi;  // bucket-major while building: [b * channels + c]
  void add_bucket() {
    lo.insert(lo.end(), channels, 0.0f);
    hi.insert(hi.end(), channels, 0.0f);
  }
  void to_planar(Buckets& out) const {
    const std::size_t n = lo.size() / std::max<std::size_t>(1, channels);
    out.min.resize(lo.size());
    out.max.resize(hi.size());
    for (std::size_t b = 0; b < n; ++b)
      for (std::size_t c = 0; c < channels; ++c) {
        out.min[c * n + b] = lo[b * channels + c];
        out.max[c * n + b] = hi[b * channels + c];
      }
  }
};

}  // namespace

Buckets from_block(std::span<const float> planar, std::size_t channels, std::int64_t count,
                   std::int64_t first_sample, std::int64_t t0_ns, double period_ns,
                   std::int64_t bucket_samples) {
  Buckets out;
  out.channels = channels;
  Accumulator acc{channels, {}, {}};
  const auto n = static_cast<std::size_t>(count);
  std::int64_t k = 0;
  while (k < count) {
    const std::int64_t index = first_sample + k;
    const std::int64_t edge = (index / bucket_samples + 1) * bucket_samples;
    const std::int64_t k_end = std::min(count, edge - first_sample);
    out.first_sample.push_back(index);
    out.count.push_back(k_end - k);
    out.t0_ns.push_back(codec::sample_time_ns(t0_ns, k, period_ns));
    out.t_end_ns.push_back(codec::sample_time_ns(t0_ns, k_end - 1, period_ns));
    acc.add_bucket();
    const std::size_t b = out.count.size() - 1;
    for (std::size_t c = 0; c < channels; ++c) {
      const float* p = planar.data() + c * n;
      const auto [mn, mx] = std::minmax_element(p + k, p + k_end);
      acc.lo[b * channels + c] = *mn;
      acc.hi[b * channels + c] = *mx;
    }
    k = k_end;
  }
  acc.to_planar(out);
  return out;
}

void concat(Buckets& to, const Buckets& from) {
  if (from.size() == 0) return;
  if (to.size() == 0) {
    to = from;
    return;
  }
  if (to.channels != from.channels) throw InvalidArgument("summary channels differ");
  const std::size_t n = to.size(), m = from.size(), c_n = to.channels;
  std::vector<float> lo((n + m) * c_n), hi((n + m) * c_n);
  for (std::size_t c = 0; c < c_n; ++c) {
    std::copy_n(to.min.begin() + static_cast<std::ptrdiff_t>(c * n), n, lo.begin() + static_cast<std::ptrdiff_t>(c * (n + m)));
    std::copy_n(from.min.begin() + static_cast<std::ptrdiff_t>(c * m), m, lo.begin() + static_cast<std::ptrdiff_t>(c * (n + m) + n));
    std::copy_n(to.max.begin() + static_cast<std::ptrdiff_t>(c * n), n, hi.begin() + static_cast<std::ptrdiff_t>(c * (n + m)));
    std::copy_n(from.max.begin() + static_cast<std::ptrdiff_t>(c * m), m, hi.begin() + static_cast<std::ptrdiff_t>(c * (n + m) + n));
  }
  to.min.swap(lo);
  to.max.swap(hi);
  to.first_sample.insert(to.first_sample.end(), from.first_sample.begin(), from.first_sample.end());
  to.count.insert(to.count.end(), from.count.begin(), from.count.end());
  to.t0_ns.insert(to.t0_ns.end(), from.t0_ns.begin(), from.t0_ns.end());
  to.t_end_ns.insert(to.t_end_ns.end(), from.t_end_ns.begin(), from.t_end_ns.end());
}

Buckets merge(const Buckets& in, std::size_t group) {
  group = std::max<std::size_t>(1, group);
  Buckets out;
  out.channels = in.channels;
  Accumulator acc{in.channels, {}, {}};
  for (std::size_t b = 0; b < in.size(); b += group) {
    const std::size_t e = std::min(in.size(), b + group);
    std::int64_t samples = 0;
    for (std::size_t i = b; i < e; ++i) samples += in.count[i];
    out.first_sample.push_back(in.first_sample[b]);
    out.count.push_back(samples);
    out.t0_ns.push_back(in.t0_ns[b]);
    out.t_end_ns.push_back(in.t_end_ns[e - 1]);
    acc.add_bucket();
    const std::size_t ob = out.size() - 1;
    for (std::size_t c = 0; c < in.channels; ++c) {
      float lo = in.min_of(c, b), hi = in.max_of(c, b);
      for (std::size_t i = b + 1; i < e; ++i) {
        lo = std::min(lo, in.min_of(c, i));
        hi = std::max(hi, in.max_of(c, i));
      }
      acc.lo[ob * in.channels + c] = lo;
      acc.hi[ob * in.channels + c] = hi;
    }
  }
  acc.to_planar(out);
  return out;
}

Buckets slice(const Buckets& in, std::size_t begin, std::size_t end) {
  Buckets out;
  out.channels = in.channels;
  end = std::min(end, in.size());
  begin = std::min(begin, end);
  const auto b = static_cast<std::ptrdiff_t>(begin), e = static_cast<std::ptrdiff_t>(end);
  out.first_sample.assign(in.first_sample.begin() + b, in.first_sample.begin() + e);
  out.count.assign(in.count.begin() + b, in.count.begin() + e);
  out.t0_ns.assign(in.t0_ns.begin() + b, in.t0_ns.begin() + e);
  out.t_end_ns.assign(in.t_end_ns.begin() + b, in.t_end_ns.begin() + e);
  const std::size_t n = in.size(), m = end - begin;
  out.min.resize(m * in.channels);
  out.max.resize(m * in.channels);
  for (std::size_t c = 0; c < in.channels; ++c) {
    std::copy_n(in.min.begin() + static_cast<std::ptrdiff_t>(c * n + begin), m, out.min.begin() + static_cast<std::ptrdiff_t>(c * m));
    std::copy_n(in.max.begin() + static_cast<std::ptrdiff_t>(c * n + begin), m, out.max.begin() + static_cast<std::ptrdiff_t>(c * m));
  }
  return out;
}

std::int64_t widest_ns(const Buckets& b) {
  std::int64_t w = 0;
  for (std::size_t i = 0; i < b.size(); ++i) w = std::max(w, b.t_end_ns[i] - b.t0_ns[i]);
  return w;
}

std::vector<std::byte> encode(const Buckets& b) {
  const std::size_t n = b.size();
  if (n == 0 || b.channels == 0) throw InvalidArgument("a summary needs at least one bucket and channel");
  std::vector<std::byte> out;
  out.push_back(static_cast<std::byte>(kSummaryFormat));
  codec::put_varint(out, n);
  codec::put_varint(out, b.channels);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t gap = i == 0 ? b.first_sample[0] : b.first_sample[i] - (b.first_sample[i - 1] + b.count[i - 1]);
    if (gap < 0 || b.count[i] <= 0 || b.t_end_ns[i] < b.t0_ns[i]) {
      throw InvalidArgument("summary bucket " + std::to_string(i) + " overlaps its predecessor or is empty");
    }
    codec::put_varint(out, static_cast<std::uint64_t>(gap));
    codec::put_varint(out, static_cast<std::uint64_t>(b.count[i]));
    codec::put_varint(out, codec::zigzag(i == 0 ? b.t0_ns[0] : b.t0_ns[i] - b.t_end_ns[i - 1]));
    codec::put_varint(out, static_cast<std::uint64_t>(b.t_end_ns[i] - b.t0_ns[i]));
  }
  // Interleave min/max per channel so each becomes one codec channel.
  std::vector<float> planar(2 * b.channels * n);
  for (std::size_t c = 0; c < b.channels; ++c) {
    std::copy_n(b.min.begin() + static_cast<std::ptrdiff_t>(c * n), n, planar.begin() + static_cast<std::ptrdiff_t>((2 * c) * n));
    std::copy_n(b.max.begin() + static_cast<std::ptrdiff_t>(c * n), n, planar.begin() + static_cast<std::ptrdiff_t>((2 * c + 1) * n));
  }
  const auto values = codec::encode_compact(planar, 2 * b.channels, n);
  out.insert(out.end(), values.begin(), values.end());
  return out;
}

Buckets decode(std::span<const std::byte> bytes, std::size_t channels) {
  if (bytes.empty() || static_cast<std::uint8_t>(bytes[0]) != kSummaryFormat) corrupt_summary("unknown format");
  std::size_t pos = 1;
  const std::uint64_t n = get_uvarint(bytes, pos);
  const std::uint64_t ch = get_uvarint(bytes, pos);
  if (ch != channels) {
    corrupt_summary(std::to_string(ch) + " channels; the run has " + std::to_string(channels));
  }
  if (n == 0 || n > bytes.size()) corrupt_summary(std::to_string(n) + " buckets in " + std::to_string(bytes.size()) + " bytes");
  Buckets b;
  b.channels = channels;
  for (std::uint64_t i = 0; i < n; ++i) {
    const auto gap = static_cast<std::int64_t>(get_uvarint(bytes, pos));
    const auto count = static_cast<std::int64_t>(get_uvarint(bytes, pos));
    const std::int64_t dt0 = codec::unzigzag(get_uvarint(bytes, pos));
    const auto span = static_cast<std::int64_t>(get_uvarint(bytes, pos));
    const std::int64_t first = i == 0 ? gap : b.first_sample.back() + b.count.back() + gap;
    const std::int64_t t0 = i == 0 ? dt0 : b.t_end_ns.back() + dt0;
    b.first_sample.push_back(first);
    b.count.push_back(count);
    b.t0_ns.push_back(t0);
    b.t_end_ns.push_back(t0 + span);
  }
  std::vector<float> planar(2 * channels * n);
  codec::decode_compact(bytes.subspan(pos), 2 * channels, n, planar);
  b.min.resize(channels * n);
  b.max.resize(channels * n);
  for (std::size_t c = 0; c < channels; ++c) {
    std::copy_n(planar.begin() + static_cast<std::ptrdiff_t>((2 * c) * n), n, b.min.begin() + static_cast<std::ptrdiff_t>(c * n));
    std::copy_n(planar.begin() + static_cast<std::ptrdiff_t>((2 * c + 1) * n), n, b.max.begin() + static_cast<std::ptrdiff_t>(c * n));
  }
  return b;
}

}  // namespace db::summary
