#include "server/stream/frame_codec.hpp"

#include <cstring>
#include <stdexcept>

namespace server::stream {

namespace {
template <typename T>
void put(std::string& out, std::size_t& at, T value) {
  // Little-endian on every supported target (x86-64, aarch64); byte-wise so it is explicit.
  for (std::size_t i = 0; i < sizeof(T); ++i)
    out[at++] = static_cast<char>((static_cast<std::uint64_t>(value) >> (8 * i)) & 0xff);
}
template <typename T>
T get(const std::string& in, std::size_t& at) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i)
    v |= static_cast<std::uint64_t>(static_cast<unsigned char>(in[at++])) << (8 * i);
  return static_cast<T>(v);
}
std::size_t padded_ids_bytes(std::size_t channels) { return (2 * channels + 3) / 4 * 4; }
}  // namespace

std::size_t telemetry_frame_size(std::size_t channels, std::size_t samples) {
  return kFrameHeaderBytes + padded_ids_bytes(channels) + 4 * channels * samples;
}

std::string encode_telemetry_frame(const std::vector<std::uint16_t>& channel_ids,
                                   std::uint64_t first_sample_time_ns, std::uint32_t period_ns,
                                   std::uint32_t sequence, const std::vector<float>& data) {
  const std::size_t n = channel_ids.size();
  if (n == 0 || data.size() % n != 0)
    throw std::invalid_argument("frame data size must be a multiple of the channel count");
  const std::size_t m = data.size() / n;
  std::string out(telemetry_frame_size(n, m), '\0');
  std::size_t at = 0;
  put<std::uint8_t>(out, at, kTelemetryOpcode);
  put<std::uint8_t>(out, at, kFrameVersion);
  put<std::uint16_t>(out, at, static_cast<std::uint16_t>(n));
  put<std::uint32_t>(out, at, static_cast<std::uint32_t>(m));
  put<std::uint64_t>(out, at, first_sample_time_ns);
  put<std::uint32_t>(out, at, period_ns);
  put<std::uint32_t>(out, at, sequence);
  for (auto id : channel_ids) put<std::uint16_t>(out, at, id);
  at = kFrameHeaderBytes + padded_ids_bytes(n);
  for (float f : data) {
    std::uint32_t bits;
    std::memcpy(&bits, &f, 4);
    put<std::uint32_t>(out, at, bits);
  }
  return out;
}

DecodedFrame decode_telemetry_frame(const std::string& frame) {
  if (frame.size() < kFrameHeaderBytes) throw std::invalid_argument("frame shorter than its header");
  std::size_t at = 0;
  DecodedFrame d;
  if (get<std::uint8_t>(frame, at) != kTelemetryOpcode) throw std::invalid_argument("not a telemetry frame");
  if (get<std::uint8_t>(frame, at) != kFrameVersion) throw std::invalid_argument("unknown frame version");
  const std::size_t n = get<std::uint16_t>(frame, at);
  d.samples = get<std::uint32_t>(frame, at);
  d.first_sample_time_ns = get<std::uint64_t>(frame, at);
  d.period_ns = get<std::uint32_t>(frame, at);
  d.sequence = get<std::uint32_t>(frame, at);
  if (frame.size() != telemetry_frame_size(n, d.samples)) throw std::invalid_argument("frame size mismatch");
  for (std::size_t i = 0; i < n; ++i) d.channel_ids.push_back(get<std::uint16_t>(frame, at));
  at = kFrameHeaderBytes + padded_ids_bytes(n);
  d.data.resize(n * d.samples);
  for (auto& f : d.data) {
    const auto bits = get<std::uint32_t>(frame, at);
    std::memcpy(&f, &bits, 4);
  }
  return d;
}

}  // namespace server::stream
