#pragma once
/// @file
/// The boundary between WebSocket sessions (Beast, server/net) and the stream hub (no Beast).

#include <cstdint>
#include <memory>
#include <string>

#include "server/http/api_types.hpp"

namespace server::stream {

/// One connected WebSocket client as the hub sees it. Thread-safe.
class StreamClient {
 public:
  virtual ~StreamClient() = default;
  /// Queues a message unless that would exceed the client's byte bound; never blocks.
  /// Returns false when the message was dropped.
  virtual bool try_send(std::shared_ptr<const std::string> message, bool binary) = 0;
  /// Bytes currently queued and not yet written to the socket.
  virtual std::size_t queued_bytes() const = 0;
};

/// Receives session life-cycle and client text messages (implemented by StreamHub).
class StreamSink {
 public:
  virtual ~StreamSink() = default;
  virtual std::uint64_t on_open(std::shared_ptr<StreamClient> client, const http::Principal& who) = 0;
  virtual void on_message(std::uint64_t client_id, const std::string& text) = 0;
  virtual void on_close(std::uint64_t client_id) = 0;
};

}  // namespace server::stream
