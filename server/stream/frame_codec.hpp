#pragma once
/// @file
/// Binary telemetry frame of WS /api/stream (docs/api.md), all little-endian:
///   u8 opcode=0x01 | u8 version=1 | u16 N channels | u32 M samples | u64 first sample time ns |
///   u32 sample period ns | u32 frame sequence | u16 × N channel ids, zero-padded to 4 bytes |
///   f32 × M × N sample-major (s0c0, s0c1, …).

#include <cstdint>
#include <string>
#include <vector>

namespace server::stream {

inline constexpr std::uint8_t kTelemetryOpcode = 0x01;
inline constexpr std::uint8_t kFrameVersion = 1;
inline constexpr std::size_t kFrameHeaderBytes = 24;

/// Size in bytes of a frame with `channels` channels and `samples` samples.
std::size_t telemetry_frame_size(std::size_t channels, std::size_t samples);

/// Encodes a frame. `data` holds samples × channel_ids.size() floats, sample-major.
std::string encode_telemetry_frame(const std::vector<std::uint16_t>& channel_ids,
                                   std::uint64_t first_sample_time_ns, std::uint32_t period_ns,
                                   std::uint32_t sequence, const std::vector<float>& data);

struct DecodedFrame {
  std::vector<std::uint16_t> channel_ids;
  std::uint64_t first_sample_time_ns = 0;
  std::uint32_t period_ns = 0;
  std::uint32_t sequence = 0;
  std::uint32_t samples = 0;
  std::vector<float> data;
};

/// Decodes a frame (for tests and clients written in C++). Throws std::invalid_argument on a
/// malformed frame.
DecodedFrame decode_telemetry_frame(const std::string& frame);

}  // namespace server::stream
