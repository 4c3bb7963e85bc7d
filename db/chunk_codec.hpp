#pragma once
/// @file
/// Compact, lossless encoding of a planar float32 sample chunk (internal to db/).
///
/// Every value decodes to the float32 that was appended, bit for bit. Each channel of a chunk is
/// coded on its own, so a read of a few channels decodes only those:
///   - `constant`: every sample has the same bit pattern (state, flags, references at rest);
///   - `scaled_integer`: every sample is float(double(n) * scale) for an integer n and one scale of
///     kScales (the bus's integers: sensor nm, drive mA, encoder counts, plain counters). The
///     integers are stored, not the floats: this is where the rig's quantisation is recovered;
///   - `float_bits`: any other float, as its bit pattern mapped to an order-preserving integer.
/// Integers (of either kind) are predicted by a polynomial of order 0 (the chunk's minimum), 1 or 2
/// (the cheapest for the chunk), the residuals divided by their greatest common divisor (an ADC step
/// of 15 nm is 15 counts of 1 nm), zig-zag mapped (orders 1, 2), cut to the narrowest byte width
/// that holds them and split into byte planes (format below).
///
/// Encoding (little-endian):
///   chunk    := u8 format (=1), u8 0, u16 channels, u32 samples, u32 end[channels], segment...
///               end[c] is the end offset of channel c's segment, counted from the first segment
///   segment  := u8 kind, then
///               constant:        u32 bits
///               scaled_integer:  u8 scale_id, body
///               float_bits:      body
///   body     := u8 order, u8 width, u8 packed, varint zigzag(head0), [order 2: varint
///               zigzag(head1)], varint gcd, then `width` byte planes of the residuals from index
///               `order` on (order 0: all), divided by gcd (plane b holds byte b of every residual);
///               plane b is zstd-compressed, preceded by its varint length, if bit b of `packed` is
///               set, else raw. head0 = the minimum (order 0) or the first value; head1 = x1 - x0.
/// Each plane is compressed on its own (its own Huffman table; a plane of noise stays raw, which
/// also spares the reader its decompression).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace db::codec {

/// Value of the `encoding` column of sample_chunks.
enum class ChunkEncoding : std::int64_t {
  float32_planar = 0,  ///< the plain planar float32 BLOB (sample_codec.hpp)
  compact = 1,         ///< this file's format
};

/// How one channel of one chunk was coded (for the benchmark and tests).
enum class ChannelCoding : std::uint8_t { constant = 0, scaled_integer = 1, float_bits = 2 };

/// The scales of `scaled_integer`: a value v is stored as n when float(double(n) * scale) == v.
/// Index = scale_id (stored; append only). The products are spelled as the rig's conversions
/// compute them (rt/bus/process_image.hpp), so the doubles are the same and so are the floats.
/// They are tried in this order, coarsest first: a float32 has only 24 bits, so a finer scale
/// would also reproduce values of a coarser grid, with larger integers and no common divisor. A
/// scale applies only where it is coarser than the float's resolution (|n| < 2^23): on a finer grid
/// every float would pass.
inline constexpr double kScales[] = {
    1.0,                                         // counters, state, flags
    2.0 * 3.14159265358979323846 / 65536,        // encoder, counts -> rad
    1e-3,                                        // drive current, mA -> A
    1e-9,                                        // sensor position, nm -> m
};

struct ChannelReport {
  ChannelCoding coding{};
  int scale_id{-1};       ///< scaled_integer only
  int order{0};           ///< predictor order
  int width{0};           ///< residual bytes
  bool zstd{false};
  std::size_t bytes{0};   ///< segment size
};

/// The integers a channel is coded as: for scaled_integer the n of every value, for float_bits the
/// order-preserving map of its bit pattern, for constant zeros. (For the benchmark's entropy
/// figures; encode_compact uses the same.)
struct IntegerForm {
  ChannelCoding coding;
  int scale_id;  ///< scaled_integer only, else -1
};
IntegerForm to_integers(std::span<const float> values, std::vector<std::int64_t>& out);

/// Encodes `count` samples of `channels` planar channels. `report`, if given, receives one entry
/// per channel.
std::vector<std::byte> encode_compact(std::span<const float> planar, std::size_t channels,
                                      std::size_t count,
                                      std::vector<ChannelReport>* report = nullptr);

/// Bytes of the header and directory of a chunk of `channels` channels: the prefix a reader needs
/// before it can locate any channel's segment.
inline std::size_t compact_header_bytes(std::size_t channels) { return 8 + 4 * channels; }

/// Byte range [begin, end) of channel c's segment, from the chunk's first
/// compact_header_bytes(channels) bytes. Checks the header against the expected shape and the
/// BLOB's size; throws db::StorageError naming what is inconsistent.
std::pair<std::size_t, std::size_t> compact_segment(std::span<const std::byte> header,
                                                    std::size_t channels, std::size_t count,
                                                    std::size_t total_bytes, std::size_t c);

/// Decodes one channel's segment of `out.size()` samples; throws db::StorageError if it is
/// malformed.
void decode_segment(std::span<const std::byte> segment, std::span<float> out);

/// Decodes a whole compact chunk into planar order (out.size() == channels * count).
void decode_compact(std::span<const std::byte> bytes, std::size_t channels, std::size_t count,
                    std::span<float> out);

std::string to_string(ChannelCoding coding);

}  // namespace db::codec
