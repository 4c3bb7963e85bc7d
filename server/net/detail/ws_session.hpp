#pragma once
/// @file
/// One WebSocket connection of /api/stream (net/http_server.cpp only): a read loop for the client's
/// control messages and one write loop over a queue bounded in bytes. try_send (any thread)
/// reserves the bytes before posting to the connection's strand and refuses what would exceed
/// ws_send_queue_bytes (text gets 64 KiB more, so a drop notice still fits); a refused message is
/// the stream hub's to count.

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>

#include <boost/asio/post.hpp>

#include "server/net/detail/beast_common.hpp"
#include "server/net/http_server.hpp"
#include "server/stream/stream_client.hpp"

namespace server::net::detail {

class WsSession : public std::enable_shared_from_this<WsSession>, public stream::StreamClient {
 public:
  WsSession(tcp::socket&& socket, const HttpServerOptions& options, stream::StreamSink& sink)
      : ws_(std::move(socket)), options_(options), sink_(sink) {}

  void run(bhttp::request<bhttp::string_body> req, http::Principal who, std::string subprotocol) {
    who_ = std::move(who);
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator([subprotocol](websocket::response_type& res) {
      res.set(bhttp::field::server, "bc-server");
      if (!subprotocol.empty()) res.set(bhttp::field::sec_websocket_protocol, subprotocol);
    }));
    ws_.read_message_max(options_.ws_max_client_message_bytes);
    // One WebSocket frame per message: Beast would otherwise cut each telemetry block into 4 KiB
    // fragments (ten frame headers per 40 KB block at full rate) for no benefit to the client.
    ws_.auto_fragment(false);
    // Accept the upgrade
    ws_.async_accept(req, beast::bind_front_handler(&WsSession::on_accept, shared_from_this()));
  }

  bool try_send(std::shared_ptr<const std::string> message, bool binary) override {
    if (closed_.load()) return false;
    const std::size_t size = message->size();
    // Text (events, drop notices) may use a small reserve above the telemetry bound so the client
    // still learns about drops while its queue is full of frames.
    const std::size_t limit = options_.ws_send_queue_bytes + (binary ? 0 : (64u << 10));
    std::size_t current = queued_bytes_.load();
    do {
      if (current + size > limit) return false;
    } while (!queued_bytes_.compare_exchange_weak(current, current + size));
    asio::post(ws_.get_executor(), [self = shared_from_this(), message = std::move(message), binary] {
      self->on_send(message, binary);
    });
    return true;
  }

  std::size_t queued_bytes() const override { return queued_bytes_.load(); }

 private:
  void on_accept(beast::error_code ec) {
    if (ec) return fail(ec, "websocket accept");
    client_id_ = sink_.on_open(shared_from_this(), who_);
    registered_ = true;
    do_read();
  }

  void do_read() {
    // Read a client control message
    ws_.async_read(buffer_, beast::bind_front_handler(&WsSession::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec) {
      fail(ec, "websocket read");
      return shutdown();
    }
    if (ws_.got_text()) {
      sink_.on_message(client_id_, beast::buffers_to_string(buffer_.data()));
    } else {
      sink_.on_message(client_id_, "\x01binary");  // the hub answers with an error message
    }
    buffer_.consume(buffer_.size());
    do_read();
  }

  void on_send(std::shared_ptr<const std::string> message, bool binary) {
    if (closed_.load()) {
      queued_bytes_ -= message->size();
      return;
    }
    queue_.push_back({std::move(message), binary});
    if (queue_.size() > 1) return;  // a write is in flight; on_write continues
    do_write();
  }

  void do_write() {
    // Write the front message; it stays queued until on_write
    ws_.binary(queue_.front().binary);
    ws_.async_write(asio::buffer(*queue_.front().data),
                    beast::bind_front_handler(&WsSession::on_write, shared_from_this()));
  }

  void on_write(beast::error_code ec, std::size_t) {
    queued_bytes_ -= queue_.front().data->size();
    queue_.pop_front();
    if (ec) {
      fail(ec, "websocket write");
      return shutdown();
    }
    if (!queue_.empty()) do_write();
  }

  void shutdown() {
    if (closed_.exchange(true)) return;
    if (registered_) sink_.on_close(client_id_);
  }

  struct Outgoing {
    std::shared_ptr<const std::string> data;
    bool binary;
  };
  websocket::stream<beast::tcp_stream> ws_;
  const HttpServerOptions& options_;
  stream::StreamSink& sink_;
  http::Principal who_;
  beast::flat_buffer buffer_;
  std::deque<Outgoing> queue_;
  std::atomic<std::size_t> queued_bytes_{0};
  std::atomic<bool> closed_{false};
  bool registered_ = false;
  std::uint64_t client_id_ = 0;
};

}  // namespace server::net::detail
