#pragma once
/// @file
/// Fan-out of loop telemetry and server messages to WebSocket clients.
///
/// `publish()` is called by the server's telemetry pump thread (never by the loop) with full-rate
/// samples. Each client has a subscription (channel ids, decimation N: every N-th sample) and a
/// pending block; a block is sent as one binary frame about every `frame_interval_s` of loop time.
/// Sending never blocks: a frame that does not fit the client's byte-bounded queue is dropped and
/// counted, and the client gets a `dropped` text message at most once per second.

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "rt/telemetry/sample.hpp"
#include "server/stream/stream_client.hpp"

namespace server::stream {

struct StreamHubOptions {
  double sample_rate_hz = 20000.0;
  double frame_interval_s = 0.02;     ///< loop time covered by one frame
  std::size_t send_queue_limit_bytes = 4 << 20;
  std::string version = "0.1.0";
};

struct StreamClientStats {
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_dropped = 0;
  std::uint64_t bytes_dropped = 0;
};

class StreamHub : public StreamSink {
 public:
  explicit StreamHub(StreamHubOptions options);

  std::uint64_t on_open(std::shared_ptr<StreamClient> client, const http::Principal& who) override;
  void on_message(std::uint64_t client_id, const std::string& text) override;
  void on_close(std::uint64_t client_id) override;

  /// Pump side: feeds full-rate samples in time order.
  void publish(const rt::telemetry::Sample* samples, std::size_t count);
  /// Sends a JSON text message to every client (events, state, job progress).
  void broadcast(const nlohmann::json& message);

  std::size_t client_count() const;
  /// Totals over all clients that ever connected.
  StreamClientStats totals() const;

 private:
  struct ClientState {
    std::shared_ptr<StreamClient> client;
    http::Principal who;
    bool subscribed = false;
    std::vector<std::uint16_t> channel_ids;
    std::uint32_t decimation = 1;
    std::uint64_t phase = 0;            // samples seen since subscribing
    std::size_t frame_samples = 1;      // samples per frame after decimation
    std::vector<float> pending;         // sample-major
    std::size_t pending_samples = 0;
    std::uint64_t pending_first_ns = 0;
    std::uint32_t sequence = 0;
    StreamClientStats stats;
    std::uint64_t unreported_frames = 0, unreported_bytes = 0;
    std::chrono::steady_clock::time_point last_notice{};
  };

  void send_text(ClientState& state, const nlohmann::json& message);
  void handle_subscribe(ClientState& state, const nlohmann::json& message);
  void flush_frame(ClientState& state);

  StreamHubOptions options_;
  mutable std::mutex mutex_;
  std::map<std::uint64_t, ClientState> clients_;
  std::uint64_t next_id_ = 1;
  StreamClientStats closed_totals_;
};

}  // namespace server::stream
