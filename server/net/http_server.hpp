#pragma once
/// @file
/// The Beast HTTP/1.1 + WebSocket server on one port. All Beast code lives in http_server.cpp;
/// this header exposes only plain types so the rest of the server compiles without Beast.
///
/// Per connection: its own strand; body limit, header limit and an idle/read timeout; pipelined
/// requests answered in order through a bounded response queue whose write loop pops the front only
/// in on_write (as boostorg/beast#2739 advises). Requests whose route runs on the job pool complete
/// asynchronously; the I/O thread never waits for them.

#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "server/http/api_types.hpp"
#include "server/stream/stream_client.hpp"

namespace server::net {

struct HttpServerOptions {
  std::string bind_address = "127.0.0.1";
  unsigned short port = 8080;  ///< 0 = pick a free port (see HttpServer::port())
  int io_threads = 2;
  std::size_t body_limit_bytes = 1 << 20;
  std::size_t header_limit_bytes = 16 << 10;
  std::chrono::seconds request_timeout{30};
  std::size_t pipeline_limit = 8;  ///< responses queued per connection before reading pauses
  std::size_t ws_send_queue_bytes = 4 << 20;
  std::size_t ws_max_client_message_bytes = 64 << 10;
};

/// What the server asks of the application.
class Dispatcher {
 public:
  virtual ~Dispatcher() = default;
  /// Handles one request; `done` may be called on any thread, exactly once.
  virtual void dispatch(http::ApiRequest request, std::function<void(http::ApiResponse)> done) = 0;
  /// Authenticates a WebSocket upgrade (token from subprotocol or query, Origin check).
  /// Throws http::ApiError (401/403/404) to refuse. Sets `selected_subprotocol` ("" for none).
  virtual http::Principal authorize_stream(const http::ApiRequest& upgrade,
                                           std::string& selected_subprotocol) = 0;
  virtual stream::StreamSink& stream_sink() = 0;
};

class HttpServer {
 public:
  HttpServer(HttpServerOptions options, Dispatcher& dispatcher);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// Binds and starts the I/O threads. Throws std::runtime_error naming address and port.
  void start();
  /// The bound port (useful with port 0).
  unsigned short port() const;
  /// Stops accepting, closes connections, joins the I/O threads.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace server::net
