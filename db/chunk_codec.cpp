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

// n with scaled_value(n, scale) bit-identical to v, if there is one.
bool to_scaled_integer(float v, double scale, std::int64_t& n) {
  const double q = static_cast<double>(v) / scale;
  if (!(std::fabs(q) < 9.0e15)) return false;  // beyond exact double integers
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

// Residuals of predicting x[k] from the previous `order` values (fewer at the start):
// order 0: x[k] - x[0]; 1: x[k] - x[k-1]; 2: x[k] - 2 x[k-1] + x[k-2]. r[0] is unused.
// Wrapping arithmetic: residuals are exact modulo 2^64 and so is the inverse.
void residuals(const std::vector<std::int64_t>& x, int order, std::vector<std::int64_t>& r) {
  const std::size_t n = x.size();
  r.resize(n);
  const auto u = [&](std::size_t k) { return static_cast<std::uint64_t>(x[k]); };
  for (std::size_t k = 1; k < n; ++k) {
    std::uint64_t p = 0;
    if (order == 0) {
      p = u(0);
    } else if (order == 1 || k == 1) {
      p = u(k - 1);
    } else {
      p = 2 * u(k - 1) - u(k - 2);
    }
    r[k] = static_cast<std::int64_t>(u(k) - p);
  }
}

void integrate(std::vector<std::int64_t>& x, int order) {
  // x[0] is the first value, x[k>0] the residuals: rebuild in place.
  const std::size_t n = x.size();
  const auto u = [&](std::size_t k) { return static_cast<std::uint64_t>(x[k]); };
  const std::uint64_t first = n > 0 ? u(0) : 0;
  for (std::size_t k = 1; k < n; ++k) {
    std::uint64_t p = 0;
    if (order == 0) {
      p = first;
    } else if (order == 1 || k == 1) {
      p = u(k - 1);
    } else {
      p = 2 * u(k - 1) - u(k - 2);
    }
    x[k] = static_cast<std::int64_t>(u(k) + p);
  }
}

// Index of the first residual that goes into the payload: order 2 keeps its first residual (the
// first difference) in the header, so a ramp leaves nothing but zeros.
std::size_t payload_start(int order, std::size_t n) {
  return std::min<std::size_t>(n, order == 2 ? 2 : 1);
}

// Cost estimate of the payload residuals: the sum of their zig-zag bit lengths.
std::uint64_t bit_cost(const std::vector<std::int64_t>& r, std::size_t from) {
  std::uint64_t bits = 0;
  for (std::size_t k = from; k < r.size(); ++k) bits += static_cast<std::uint64_t>(std::bit_width(zigzag(r[k])));
  return bits;
}

struct Scratch {
  std::vector<std::int64_t> x, r, best;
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

// Appends the body (order, width, packing, first values, gcd, payload) of integer sequence s.x.
void put_integer_body(std::vector<std::byte>& out, Scratch& s, ChannelReport& rep) {
  const std::size_t n = s.x.size();
  int best_order = 0;
  std::uint64_t best_cost = UINT64_MAX;
  for (int order = 0; order <= kMaxOrder; ++order) {
    residuals(s.x, order, s.r);
    const std::uint64_t cost = bit_cost(s.r, payload_start(order, n));
    if (cost < best_cost) {
      best_cost = cost;
      best_order = order;
      s.best.swap(s.r);
    }
  }
  const std::size_t from = payload_start(best_order, n);
  std::uint64_t gcd = 0;
  for (std::size_t k = from; k < n; ++k) {
    const std::int64_t v = s.best[k];
    gcd = std::gcd(gcd, v < 0 ? 0 - static_cast<std::uint64_t>(v) : static_cast<std::uint64_t>(v));
  }
  // A divisor beyond INT64_MAX only arises from wrapped residuals: leave those undivided.
  if (gcd == 0 || gcd > static_cast<std::uint64_t>(INT64_MAX)) gcd = 1;
  std::uint64_t widest = 0;
  for (std::size_t k = from; k < n; ++k) {
    s.best[k] /= static_cast<std::int64_t>(gcd);  // exact: every residual is a multiple of gcd
    widest |= zigzag(s.best[k]);
  }
  const int width = static_cast<int>((std::bit_width(widest) + 7) / 8);
  out.push_back(static_cast<std::byte>(best_order));
  out.push_back(static_cast<std::byte>(width));
  const std::size_t packing_at = out.size();
  out.push_back(std::byte{0});
  put_varint(out, zigzag(s.x[0]));
  if (from == 2) put_varint(out, zigzag(s.best[1]));
  put_varint(out, gcd);
  rep.order = best_order;
  rep.width = width;
  const std::size_t m = n - from;
  if (width == 0 || m == 0) return;
  s.shuffled.resize(m * static_cast<std::size_t>(width));
  for (int b = 0; b < width; ++b) {
    std::byte* plane = s.shuffled.data() + static_cast<std::size_t>(b) * m;
    const int shift = 8 * b;
    for (std::size_t k = 0; k < m; ++k) plane[k] = static_cast<std::byte>(zigzag(s.best[from + k]) >> shift);
  }
  if (s.cctx == nullptr) s.cctx = ZSTD_createCCtx();
  std::size_t z = 0;
  if (s.cctx != nullptr) {
    s.compressed.resize(ZSTD_compressBound(s.shuffled.size()));
    z = ZSTD_compressCCtx(s.cctx, s.compressed.data(), s.compressed.size(), s.shuffled.data(),
                          s.shuffled.size(), kZstdLevel);
  }
  if (z != 0 && !ZSTD_isError(z) && z < s.shuffled.size()) {
    out[packing_at] = std::byte{1};
    out.insert(out.end(), s.compressed.begin(), s.compressed.begin() + static_cast<std::ptrdiff_t>(z));
    rep.zstd = true;
  } else {
    out.insert(out.end(), s.shuffled.begin(), s.shuffled.end());
  }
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
  const int order = in.u8();
  const int width = in.u8();
  const int packing = in.u8();
  if (order > kMaxOrder || width > 8 || packing > 1) corrupt("bad segment parameters");
  s.x.resize(n);
  if (n == 0) return;
  const std::size_t from = payload_start(order, n);
  s.x[0] = unzigzag(in.varint());
  if (from == 2) s.x[1] = unzigzag(in.varint());
  const std::uint64_t gcd = in.varint();
  if (gcd == 0) corrupt("zero divisor");
  const std::size_t m = n - from;
  const std::size_t raw = m * static_cast<std::size_t>(width);
  std::span<const std::byte> planes = in.rest();
  if (packing == 1) {
    if (s.dctx == nullptr) s.dctx = ZSTD_createDCtx();
    if (s.dctx == nullptr) throw StorageError("zstd: cannot allocate a decompression context");
    s.shuffled.resize(raw);
    const std::size_t z = ZSTD_decompressDCtx(s.dctx, s.shuffled.data(), raw, planes.data(), planes.size());
    if (ZSTD_isError(z) || z != raw) corrupt(std::string("zstd: ") + (ZSTD_isError(z) ? ZSTD_getErrorName(z) : "short payload"));
    planes = s.shuffled;
  } else if (planes.size() != raw) {
    corrupt("payload has " + std::to_string(planes.size()) + " bytes, expected " + std::to_string(raw));
  }
  for (std::size_t k = 0; k < m; ++k) {
    std::uint64_t u = 0;
    for (int b = 0; b < width; ++b)
      u |= static_cast<std::uint64_t>(static_cast<std::uint8_t>(planes[static_cast<std::size_t>(b) * m + k])) << (8 * b);
    s.x[from + k] = static_cast<std::int64_t>(static_cast<std::uint64_t>(unzigzag(u)) * gcd);
  }
  integrate(s.x, order);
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
