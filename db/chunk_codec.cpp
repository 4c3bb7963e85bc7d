// Compact lossless chunk coding (db/chunk_codec.hpp): classify, predict, shuffle, zstd.
#include "db/chunk_codec.hpp"

#include "db/errors.hpp"
#include "db/varint.hpp"

#include <zstd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <numeric>

namespace db::codec {
namespace {

static_assert(std::endian::native == std::endian::little, "the chunk format is little-endian");

constexpr std::uint8_t kFormat = 1;
constexpr int kMaxOrder = 2;
// zstd level 1: on these residuals higher levels gain < 1 % and cost 2-3x the time (measured
// with bench_db_codec on the twin's recordings).
constexpr int kZstdLevel = 1;
// A byte plane is stored compressed only if that saves more than this many bytes.
constexpr std::size_t kMinPlaneGain = 16;
// A scale is tried on the whole channel only if these leading samples fit it.
constexpr std::size_t kScaleProbe = 16;

[[noreturn]] void corrupt(const std::string& what) {
  throw StorageError("compact sample chunk is corrupt: " + what);
}

std::uint32_t float_bits(float v) { return std::bit_cast<std::uint32_t>(v); }

// Order-preserving map of float bit patterns to unsigned integers (and back): close floats get
// close integers, so predicted residuals are small.
std::uint32_t ordered_from_bits(std::uint32_t b) {
  return (b & 0x8000'0000u) != 0 ? ~b : (b | 0x8000'0000u);
}
std::uint32_t bits_from_ordered(std::uint32_t o) {
  return (o & 0x8000'0000u) != 0 ? (o & 0x7FFF'FFFFu) : ~o;
}

float scaled_value(std::int64_t n, double scale) {
  return static_cast<float>(static_cast<double>(n) * scale);
}

// n with scaled_value(n, scale) bit-identical to v, if there is one. Only where the grid is
// coarser than the float's own resolution (|n| < 2^23, so ulp(v) < scale): on a finer grid every
// float has such an n, and a continuous signal would pass as "integers" far larger than its bits.
bool to_scaled_integer(float v, double scale, std::int64_t& n) {
  const double q = static_cast<double>(v) / scale;
  if (!(std::fabs(q) < 8388608.0)) return false;
  n = std::llround(q);
  return float_bits(scaled_value(n, scale)) == float_bits(v);
}

class Reader {
 public:
  explicit Reader(std::span<const std::byte> b) : b_(b) {}
  std::uint8_t u8() {
    need(1);
    return static_cast<std::uint8_t>(b_[pos_++]);
  }
  std::uint32_t u32() {
    need(4);
    std::uint32_t v;
    std::memcpy(&v, b_.data() + pos_, 4);
    pos_ += 4;
    return v;
  }
  std::uint64_t varint() {
    std::uint64_t v = 0;
    if (!get_varint(b_, pos_, v)) corrupt("segment ends inside a number");
    return v;
  }
  std::span<const std::byte> rest() const { return b_.subspan(pos_); }

 private:
  void need(std::size_t n) const {
    if (b_.size() - pos_ < n) corrupt("segment ends early");
  }
  std::span<const std::byte> b_;
  std::size_t pos_ = 0;
};

// Prediction of x[k] and what the header keeps to undo it (wrapping arithmetic: exact mod 2^64):
//   order 0: r[k] = x[k] - min(x) for every k (>= 0, so not zig-zagged); head0 = min
//   order 1: r[k] = x[k] - x[k-1] for k >= 1; head0 = x[0]
//   order 2: r[k] = x[k] - 2 x[k-1] + x[k-2] for k >= 2; head0 = x[0], head1 = x[1] - x[0]
// Residuals r[from..n) go into the payload; for orders 1 and 2 zig-zag mapped.
struct Prediction {
  int order = 0;
  std::size_t from = 0;
  std::uint64_t head0 = 0, head1 = 0;
};

std::size_t payload_start(int order, std::size_t n) {
  return std::min<std::size_t>(n, static_cast<std::size_t>(order));
}

// The payload values (what gets shuffled) of residuals r under `order`.
std::uint64_t payload_value(std::int64_t r, int order) {
  return order == 0 ? static_cast<std::uint64_t>(r) : zigzag(r);
}

Prediction predict(const std::vector<std::int64_t>& x, int order, std::vector<std::int64_t>& r) {
  const std::size_t n = x.size();
  r.resize(n);
  Prediction p;
  p.order = order;
  p.from = payload_start(order, n);
  const auto u = [&](std::size_t k) { return static_cast<std::uint64_t>(x[k]); };
  if (order == 0) {
    const std::int64_t lo = *std::min_element(x.begin(), x.end());
    p.head0 = static_cast<std::uint64_t>(lo);
    for (std::size_t k = 0; k < n; ++k) r[k] = static_cast<std::int64_t>(u(k) - p.head0);
    return p;
  }
  p.head0 = u(0);
  if (order == 1) {
    for (std::size_t k = 1; k < n; ++k) r[k] = static_cast<std::int64_t>(u(k) - u(k - 1));
    return p;
  }
  if (n >= 2) p.head1 = u(1) - u(0);
  for (std::size_t k = 2; k < n; ++k) r[k] = static_cast<std::int64_t>(u(k) - 2 * u(k - 1) + u(k - 2));
  return p;
}

// Rebuilds x in place from its residuals x[from..n) and the header values.
void reconstruct(std::vector<std::int64_t>& x, const Prediction& p) {
  const std::size_t n = x.size();
  if (n == 0) return;
  auto* u = reinterpret_cast<std::uint64_t*>(x.data());  // same object, unsigned view (wrapping)
  if (p.order == 0) {
    for (std::size_t k = 0; k < n; ++k) u[k] += p.head0;
    return;
  }
  u[0] = p.head0;
  if (p.order == 1) {
    for (std::size_t k = 1; k < n; ++k) u[k] += u[k - 1];
    return;
  }
  if (n >= 2) u[1] = u[0] + p.head1;
  for (std::size_t k = 2; k < n; ++k) u[k] += 2 * u[k - 1] - u[k - 2];
}

// Cost estimate of a prediction: the sum of the bit lengths of its zig-zagged residuals, taken
// about the middle of their range for order 0 (its payload is x - min, which Huffman coding costs
// by its spread, not by its offset: measuring from the minimum would favour order 1 on white noise,
// whose differences have twice its variance).
std::uint64_t bit_cost(const std::vector<std::int64_t>& r, const Prediction& p) {
  std::uint64_t bits = 0;
  if (p.order == 0) {
    std::uint64_t hi = 0;
    for (std::size_t k = 0; k < r.size(); ++k) hi = std::max(hi, static_cast<std::uint64_t>(r[k]));
    const std::uint64_t mid = hi / 2;
    for (std::size_t k = 0; k < r.size(); ++k)
      bits += static_cast<std::uint64_t>(std::bit_width(zigzag(static_cast<std::int64_t>(static_cast<std::uint64_t>(r[k]) - mid))));
    return bits;
  }
  for (std::size_t k = p.from; k < r.size(); ++k) bits += static_cast<std::uint64_t>(std::bit_width(zigzag(r[k])));
  return bits;
}

struct Scratch {
  std::vector<std::int64_t> x, r, best;
  std::vector<std::uint64_t> values;  ///< payload values before shuffling / after unshuffling
  std::vector<std::byte> shuffled, compressed;
  ZSTD_CCtx* cctx = nullptr;
  ZSTD_DCtx* dctx = nullptr;
  Scratch() = default;
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  ~Scratch() {
    ZSTD_freeCCtx(cctx);
    ZSTD_freeDCtx(dctx);
  }
};

Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

// Appends the body (order, width, packing, header values, gcd, payload) of integer sequence s.x.
void put_integer_body(std::vector<std::byte>& out, Scratch& s, ChannelReport& rep) {
  const std::size_t n = s.x.size();
  Prediction best;
  std::uint64_t best_cost = UINT64_MAX;
  for (int order = 0; order <= kMaxOrder; ++order) {
    const Prediction p = predict(s.x, order, s.r);
    const std::uint64_t cost = bit_cost(s.r, p);
    if (cost < best_cost) {
      best_cost = cost;
      best = p;
      s.best.swap(s.r);
    }
  }
  std::uint64_t gcd = 0;
  for (std::size_t k = best.from; k < n; ++k) {
    const std::int64_t v = s.best[k];
    gcd = std::gcd(gcd, v < 0 ? 0 - static_cast<std::uint64_t>(v) : static_cast<std::uint64_t>(v));
  }
  // A divisor beyond INT64_MAX only arises from wrapped residuals: leave those undivided.
  if (gcd == 0 || gcd > static_cast<std::uint64_t>(INT64_MAX)) gcd = 1;
  const std::size_t m = n - best.from;
  s.values.resize(m);
  std::uint64_t widest = 0;
  for (std::size_t k = 0; k < m; ++k) {
    // Exact: every residual is a multiple of gcd.
    const std::int64_t q = gcd == 1 ? s.best[best.from + k] : s.best[best.from + k] / static_cast<std::int64_t>(gcd);
    s.values[k] = payload_value(q, best.order);
    widest |= s.values[k];
  }
  const int width = static_cast<int>((std::bit_width(widest) + 7) / 8);
  out.push_back(static_cast<std::byte>(best.order));
  out.push_back(static_cast<std::byte>(width));
  const std::size_t packing_at = out.size();
  out.push_back(std::byte{0});
  put_varint(out, zigzag(static_cast<std::int64_t>(best.head0)));
  if (best.order == 2) put_varint(out, zigzag(static_cast<std::int64_t>(best.head1)));
  put_varint(out, gcd);
  rep.order = best.order;
  rep.width = width;
  if (width == 0 || m == 0) return;
  if (s.cctx == nullptr) {
    s.cctx = ZSTD_createCCtx();
    if (s.cctx != nullptr) {
      ZSTD_CCtx_setParameter(s.cctx, ZSTD_c_compressionLevel, kZstdLevel);
      ZSTD_CCtx_setParameter(s.cctx, ZSTD_c_contentSizeFlag, 0);  // the decoder knows the size
      ZSTD_CCtx_setParameter(s.cctx, ZSTD_c_dictIDFlag, 0);
    }
  }
  s.shuffled.resize(m);
  s.compressed.resize(ZSTD_compressBound(m));
  std::uint8_t packed = 0;
  for (int b = 0; b < width; ++b) {
    // Each byte plane on its own: its own Huffman table, and planes of noise stay raw (nothing
    // to gain, and nothing to decompress on reading).
    auto* plane = reinterpret_cast<std::uint8_t*>(s.shuffled.data());
    const int shift = 8 * b;
    for (std::size_t k = 0; k < m; ++k) plane[k] = static_cast<std::uint8_t>(s.values[k] >> shift);
    std::size_t z = 0;
    if (s.cctx != nullptr) z = ZSTD_compress2(s.cctx, s.compressed.data(), s.compressed.size(), plane, m);
    if (z != 0 && !ZSTD_isError(z) && z + kMinPlaneGain < m) {
      packed = static_cast<std::uint8_t>(packed | (1u << b));
      put_varint(out, z);
      out.insert(out.end(), s.compressed.begin(), s.compressed.begin() + static_cast<std::ptrdiff_t>(z));
    } else {
      out.insert(out.end(), s.shuffled.begin(), s.shuffled.end());
    }
  }
  out[packing_at] = static_cast<std::byte>(packed);
  rep.zstd = packed != 0;
}

void encode_channel(std::span<const float> v, std::vector<std::byte>& out, ChannelReport& rep) {
  Scratch& s = scratch();
  const IntegerForm form = to_integers(v, s.x);
  rep.coding = form.coding;
  rep.scale_id = form.scale_id;
  out.push_back(static_cast<std::byte>(form.coding));
  if (form.coding == ChannelCoding::constant) {
    const std::uint32_t b0 = float_bits(v[0]);
    const auto* p = reinterpret_cast<const std::byte*>(&b0);
    out.insert(out.end(), p, p + 4);
    return;
  }
  if (form.coding == ChannelCoding::scaled_integer) out.push_back(static_cast<std::byte>(form.scale_id));
  put_integer_body(out, s, rep);
}

// Reads a body of n values into s.x.
void read_integer_body(Reader& in, std::size_t n, Scratch& s) {
  Prediction p;
  p.order = in.u8();
  const int width = in.u8();
  const int packing = in.u8();
  if (p.order > kMaxOrder || width > 8 || (packing >> width) != 0) corrupt("bad segment parameters");
  p.from = payload_start(p.order, n);
  p.head0 = static_cast<std::uint64_t>(unzigzag(in.varint()));
  if (p.order == 2) p.head1 = static_cast<std::uint64_t>(unzigzag(in.varint()));
  const std::uint64_t gcd = in.varint();
  if (gcd == 0) corrupt("zero divisor");
  s.x.resize(n);
  if (n == 0) return;
  const std::size_t m = n - p.from;
  std::span<const std::byte> rest = in.rest();
  std::size_t pos = 0;
  s.values.assign(m, 0);
  s.shuffled.resize(m);
  for (int b = 0; b < width; ++b) {
    const std::uint8_t* plane = nullptr;
    if ((packing >> b) & 1) {
      std::uint64_t z = 0;
      if (!get_varint(rest, pos, z) || z > rest.size() - pos) corrupt("plane " + std::to_string(b) + " length");
      if (s.dctx == nullptr) s.dctx = ZSTD_createDCtx();
      if (s.dctx == nullptr) throw StorageError("zstd: cannot allocate a decompression context");
      const std::size_t got = ZSTD_decompressDCtx(s.dctx, s.shuffled.data(), m, rest.data() + pos, z);
      if (ZSTD_isError(got) || got != m) {
        corrupt(std::string("zstd: ") + (ZSTD_isError(got) ? ZSTD_getErrorName(got) : "short plane"));
      }
      pos += z;
      plane = reinterpret_cast<const std::uint8_t*>(s.shuffled.data());
    } else {
      if (rest.size() - pos < m) corrupt("plane " + std::to_string(b) + " ends early");
      plane = reinterpret_cast<const std::uint8_t*>(rest.data() + pos);
      pos += m;
    }
    const int shift = 8 * b;
    for (std::size_t k = 0; k < m; ++k) s.values[k] |= static_cast<std::uint64_t>(plane[k]) << shift;
  }
  if (pos != rest.size()) corrupt("segment has " + std::to_string(rest.size() - pos) + " bytes left over");
  auto* x = reinterpret_cast<std::uint64_t*>(s.x.data()) + p.from;
  if (p.order == 0) {
    for (std::size_t k = 0; k < m; ++k) x[k] = s.values[k] * gcd;
  } else {
    for (std::size_t k = 0; k < m; ++k) x[k] = static_cast<std::uint64_t>(unzigzag(s.values[k])) * gcd;
  }
  reconstruct(s.x, p);
}

}  // namespace

std::string to_string(ChannelCoding coding) {
  switch (coding) {
    case ChannelCoding::constant: return "constant";
    case ChannelCoding::scaled_integer: return "scaled_integer";
    case ChannelCoding::float_bits: return "float_bits";
  }
  return "unknown";
}

IntegerForm to_integers(std::span<const float> v, std::vector<std::int64_t>& out) {
  const std::size_t n = v.size();
  out.resize(n);
  if (n == 0) return {ChannelCoding::constant, -1};
  const std::uint32_t b0 = float_bits(v[0]);
  if (std::all_of(v.begin(), v.end(), [b0](float f) { return float_bits(f) == b0; })) {
    std::fill(out.begin(), out.end(), 0);
    return {ChannelCoding::constant, -1};
  }
  for (std::size_t id = 0; id < std::size(kScales); ++id) {
    const double scale = kScales[id];
    bool fits = true;
    // A few leading samples first: most channels fail a wrong scale at once.
    for (std::size_t k = 0; k < std::min(n, kScaleProbe) && fits; ++k) fits = to_scaled_integer(v[k], scale, out[k]);
    for (std::size_t k = kScaleProbe; k < n && fits; ++k) fits = to_scaled_integer(v[k], scale, out[k]);
    if (fits) return {ChannelCoding::scaled_integer, static_cast<int>(id)};
  }
  for (std::size_t k = 0; k < n; ++k) out[k] = ordered_from_bits(float_bits(v[k]));
  return {ChannelCoding::float_bits, -1};
}

std::vector<std::byte> encode_compact(std::span<const float> planar, std::size_t channels,
                                      std::size_t count, std::vector<ChannelReport>* report) {
  if (channels == 0 || count == 0 || channels > 0xFFFF || count > 0xFFFF'FFFFu || planar.size() != channels * count) {
    throw InvalidArgument("compact chunk: " + std::to_string(planar.size()) + " values for " +
                          std::to_string(channels) + " channels x " + std::to_string(count) + " samples");
  }
  std::vector<std::byte> out(compact_header_bytes(channels));
  out[0] = static_cast<std::byte>(kFormat);
  const auto ch16 = static_cast<std::uint16_t>(channels);
  const auto n32 = static_cast<std::uint32_t>(count);
  std::memcpy(out.data() + 2, &ch16, 2);
  std::memcpy(out.data() + 4, &n32, 4);
  out.reserve(out.size() + planar.size());
  if (report != nullptr) report->assign(channels, {});
  const std::size_t base = out.size();
  for (std::size_t c = 0; c < channels; ++c) {
    ChannelReport rep;
    const std::size_t before = out.size();
    encode_channel(planar.subspan(c * count, count), out, rep);
    rep.bytes = out.size() - before;
    const auto end = static_cast<std::uint32_t>(out.size() - base);
    std::memcpy(out.data() + 8 + 4 * c, &end, 4);
    if (report != nullptr) (*report)[c] = rep;
  }
  return out;
}

std::pair<std::size_t, std::size_t> compact_segment(std::span<const std::byte> header,
                                                    std::size_t channels, std::size_t count,
                                                    std::size_t total_bytes, std::size_t c) {
  const std::size_t hb = compact_header_bytes(channels);
  if (header.size() < hb || total_bytes < hb) corrupt("header of " + std::to_string(header.size()) + " bytes");
  if (static_cast<std::uint8_t>(header[0]) != kFormat) {
    corrupt("format " + std::to_string(static_cast<int>(header[0])) + " is not " + std::to_string(kFormat));
  }
  std::uint16_t ch16;
  std::uint32_t n32;
  std::memcpy(&ch16, header.data() + 2, 2);
  std::memcpy(&n32, header.data() + 4, 4);
  if (ch16 != channels || n32 != count) {
    corrupt(std::to_string(ch16) + " channels x " + std::to_string(n32) + " samples; the run expects " +
            std::to_string(channels) + " x " + std::to_string(count));
  }
  if (c >= channels) corrupt("channel " + std::to_string(c) + " out of range");
  std::uint32_t begin = 0, end = 0;
  if (c > 0) std::memcpy(&begin, header.data() + 8 + 4 * (c - 1), 4);
  std::memcpy(&end, header.data() + 8 + 4 * c, 4);
  if (begin > end || hb + end > total_bytes) corrupt("directory entry of channel " + std::to_string(c));
  return {hb + begin, hb + end};
}

void decode_segment(std::span<const std::byte> segment, std::span<float> out) {
  Reader in(segment);
  const auto kind = static_cast<ChannelCoding>(in.u8());
  const std::size_t n = out.size();
  switch (kind) {
    case ChannelCoding::constant: {
      const float v = std::bit_cast<float>(in.u32());
      std::fill(out.begin(), out.end(), v);
      return;
    }
    case ChannelCoding::scaled_integer: {
      const std::size_t id = in.u8();
      if (id >= std::size(kScales)) corrupt("scale id " + std::to_string(id));
      Scratch& s = scratch();
      read_integer_body(in, n, s);
      const double scale = kScales[id];
      for (std::size_t k = 0; k < n; ++k) out[k] = scaled_value(s.x[k], scale);
      return;
    }
    case ChannelCoding::float_bits: {
      Scratch& s = scratch();
      read_integer_body(in, n, s);
      for (std::size_t k = 0; k < n; ++k)
        out[k] = std::bit_cast<float>(bits_from_ordered(static_cast<std::uint32_t>(s.x[k])));
      return;
    }
  }
  corrupt("segment kind " + std::to_string(static_cast<int>(kind)));
}

void decode_compact(std::span<const std::byte> bytes, std::size_t channels, std::size_t count,
                    std::span<float> out) {
  if (out.size() != channels * count) throw InvalidArgument("decode_compact: output size");
  for (std::size_t c = 0; c < channels; ++c) {
    const auto [b, e] = compact_segment(bytes, channels, count, bytes.size(), c);
    decode_segment(bytes.subspan(b, e - b), out.subspan(c * count, count));
  }
}

}  // namespace db::codec
