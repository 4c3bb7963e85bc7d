// The only translation unit that includes Beast (compile time: the team shares two cores).
#include "server/net/http_server.hpp"

#include <array>
#include <atomic>
#include <cstdio>
#include <deque>
#include <iostream>
#include <stdexcept>
#include <thread>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "server/http/problem.hpp"
#include "server/http/static_files.hpp"

namespace server::net {

namespace beast = boost::beast;
namespace bhttp = beast::http;
namespace websocket = beast::websocket;
namespace asio = boost::asio;
using tcp = asio::ip::tcp;

namespace {

/// Errors that only mean "the peer went away" are not worth a log line.
void fail(beast::error_code ec, const char* what) {
  if (ec == asio::error::operation_aborted || ec == websocket::error::closed ||
      ec == beast::error::timeout || ec == asio::error::eof ||
      ec == asio::error::connection_reset || ec == asio::error::broken_pipe ||
      ec == bhttp::error::end_of_stream)
    return;
  std::cerr << "bc-server: " << what << ": " << ec.message() << "\n";
}

http::ApiRequest to_api_request(const bhttp::request<bhttp::string_body>& req) {
  http::ApiRequest out;
  out.method = std::string(req.method_string());
  http::split_target(std::string(req.target()), out.path, out.query);
  for (const auto& field : req) {
    std::string name(field.name_string());
    for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    out.headers[name] = std::string(field.value());
  }
  out.body = req.body();
  return out;
}

using Response = bhttp::response<bhttp::string_body>;
using HeaderSerializer = bhttp::response_serializer<bhttp::string_body>;

/// One queued response: a complete one, or headers plus a body pulled piece by piece from
/// `source` and sent with chunked transfer encoding (at most one piece in memory).
struct Outgoing {
  std::shared_ptr<Response> res;
  std::shared_ptr<http::BodySource> source;
  bool head = false;
  bool chunked = false;  ///< streamed over HTTP/1.1; over HTTP/1.0 the body ends at connection close
  std::unique_ptr<HeaderSerializer> header;  ///< streamed: serializes the header only
  std::string chunk_head;                    ///< "<hex size>\r\n" of the piece being written
  std::string piece;
};

Outgoing to_outgoing(const http::ApiResponse& api, unsigned version, bool keep_alive, bool head) {
  auto res = std::make_shared<Response>(static_cast<bhttp::status>(api.status), version);
  res->set(bhttp::field::server, "bc-server");
  res->set(bhttp::field::content_type, api.content_type);
  for (const auto& [name, value] : api.headers) res->set(name, value);
  res->keep_alive(keep_alive);
  Outgoing out;
  out.head = head;
  if (api.stream) {
    out.source = api.stream;
    out.chunked = version >= 11;
    if (out.chunked) res->chunked(true);
    else res->keep_alive(false);  // HTTP/1.0 has no chunked encoding: the close ends the body
  } else {
    res->body() = api.body;
    res->prepare_payload();
  }
  if (head) res->body().clear();  // Content-Length stays that of the GET body
  out.res = std::move(res);
  return out;
}

// ------------------------------------------------------------------------------------------------
// WebSocket session: one read loop, one write loop over a byte-bounded queue.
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

// ------------------------------------------------------------------------------------------------
// HTTP session: reads requests in order, answers through a bounded queue, upgrades to WebSocket.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, const HttpServerOptions& options, Dispatcher& dispatcher,
              asio::thread_pool& body_pool)
      : stream_(std::move(socket)), options_(options), dispatcher_(dispatcher), body_pool_(body_pool) {}

  void run() {
    asio::dispatch(stream_.get_executor(),
                   beast::bind_front_handler(&HttpSession::do_read, shared_from_this()));
  }

 private:
  void do_read() {
    // Read the next request with fresh limits
    parser_.emplace();
    parser_->body_limit(options_.body_limit_bytes);
    parser_->header_limit(static_cast<std::uint32_t>(options_.header_limit_bytes));
    stream_.expires_after(options_.request_timeout);
    reading_ = true;
    bhttp::async_read(stream_, buffer_, *parser_,
                      beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    reading_ = false;
    if (ec == bhttp::error::end_of_stream) return do_close();
    if (ec == bhttp::error::body_limit) return reply_and_close(413, "request body exceeds " + std::to_string(options_.body_limit_bytes) + " bytes");
    if (ec == bhttp::error::header_limit) return reply_and_close(431, "request headers exceed " + std::to_string(options_.header_limit_bytes) + " bytes");
    if (ec == beast::error::timeout || ec == asio::error::operation_aborted ||
        ec == asio::error::eof || ec == asio::error::connection_reset) {
      return do_close();
    }
    if (ec) return reply_and_close(400, std::string("malformed HTTP request: ") + ec.message());

    auto req = parser_->release();
    if (websocket::is_upgrade(req)) return upgrade(std::move(req));

    const unsigned version = req.version();
    const bool keep_alive = req.keep_alive();
    const bool head = req.method() == bhttp::verb::head;
    if (!keep_alive) closing_ = true;
    http::ApiRequest api;
    try {
      api = to_api_request(req);
    } catch (...) {
      return enqueue(to_outgoing(http::problem_from_exception(std::current_exception(), "/"), version, false, head));
    }
    awaiting_ = true;
    auto self = shared_from_this();
    dispatcher_.dispatch(std::move(api), [self, version, keep_alive, head](http::ApiResponse r) {
      auto out = std::make_shared<Outgoing>(to_outgoing(r, version, keep_alive, head));
      asio::post(self->stream_.get_executor(), [self, out] {
        self->awaiting_ = false;
        self->enqueue(std::move(*out));
      });
    });
  }

  void upgrade(bhttp::request<bhttp::string_body> req) {
    http::ApiRequest api;
    http::Principal who;
    std::string subprotocol;
    try {
      api = to_api_request(req);
      who = dispatcher_.authorize_stream(api, subprotocol);
    } catch (...) {
      return enqueue(to_outgoing(http::problem_from_exception(std::current_exception(), api.path), req.version(), false, false));
    }
    stream_.expires_never();
    auto ws = std::make_shared<WsSession>(stream_.release_socket(), options_, dispatcher_.stream_sink());
    ws->run(std::move(req), std::move(who), std::move(subprotocol));
  }

  void reply_and_close(int status, const std::string& detail) {
    closing_ = true;
    enqueue(to_outgoing(http::problem_response(status, detail, "", ""), 11, false, false));
  }

  void enqueue(Outgoing out) {
    if (!out.res->keep_alive()) closing_ = true;
    queue_.push_back(std::move(out));
    if (queue_.size() == 1) do_write();
    maybe_read();
  }

  void maybe_read() {
    if (!reading_ && !awaiting_ && !closing_ && queue_.size() < options_.pipeline_limit) do_read();
  }

  void do_write() {
    // Write the front response; it stays queued until on_write pops it (boostorg/beast#2739)
    auto& out = queue_.front();
    if (!out.source) {
      bhttp::async_write(stream_, *out.res, beast::bind_front_handler(&HttpSession::on_write, shared_from_this()));
      return;
    }
    out.header = std::make_unique<HeaderSerializer>(*out.res);
    stream_.expires_after(options_.request_timeout);
    bhttp::async_write_header(stream_, *out.header, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return fail(ec, "http write");
      if (self->queue_.front().head) return self->on_write(ec, 0);
      self->produce_next_piece();
    });
  }

  // Streamed body: pull one piece on the body pool, write it as one chunk, then pull the next;
  // so a long export holds one piece in memory and goes only as fast as the client reads.
  void produce_next_piece() {
    asio::post(body_pool_, [self = shared_from_this(), source = queue_.front().source] {
      auto piece = std::make_shared<std::string>();
      bool more = false, failed = false;
      try {
        more = source->next(*piece);
      } catch (const std::exception& e) {
        failed = true;
        std::cerr << "bc-server: streamed response aborted: " << e.what() << "\n";
      }
      asio::post(self->stream_.get_executor(),
                 [self, piece, more, failed] { self->on_piece(std::move(*piece), more, failed); });
    });
  }

  void on_piece(std::string piece, bool more, bool failed) {
    if (failed) {
      // The status line is out: the only honest signal left is closing without the last chunk.
      closing_ = true;
      beast::error_code ec;
      stream_.socket().shutdown(tcp::socket::shutdown_both, ec);
      stream_.socket().close(ec);
      return;
    }
    if (piece.empty() && more) return produce_next_piece();
    auto& out = queue_.front();
    stream_.expires_after(options_.request_timeout);  // per piece: a stalled reader times out
    if (!more && !out.chunked) return on_write({}, 0);  // need_eof: closes the connection
    if (!out.chunked) {
      out.piece = std::move(piece);
      asio::async_write(stream_, asio::buffer(out.piece), [self = shared_from_this()](beast::error_code ec, std::size_t) {
        if (ec) return fail(ec, "http write");
        self->queue_.front().piece.clear();
        self->produce_next_piece();
      });
      return;
    }
    if (!more) {
      static const char kLastChunk[] = "0\r\n\r\n";
      asio::async_write(stream_, asio::buffer(kLastChunk, sizeof kLastChunk - 1),
                        beast::bind_front_handler(&HttpSession::on_write, shared_from_this()));
      return;
    }
    out.piece = std::move(piece);
    char hex[24];
    const int n = std::snprintf(hex, sizeof hex, "%zx\r\n", out.piece.size());
    out.chunk_head.assign(hex, static_cast<std::size_t>(n));
    static const char kCrlf[] = "\r\n";
    const std::array<asio::const_buffer, 3> buffers{asio::buffer(out.chunk_head), asio::buffer(out.piece),
                                                    asio::buffer(kCrlf, 2)};
    asio::async_write(stream_, buffers, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return fail(ec, "http write");
      self->queue_.front().piece.clear();
      self->produce_next_piece();
    });
  }

  void on_write(beast::error_code ec, std::size_t) {
    if (ec) return fail(ec, "http write");
    const bool close = queue_.front().res->need_eof();
    queue_.pop_front();
    if (close) return do_close();
    if (!queue_.empty()) do_write();
    maybe_read();  // resumes reading if it paused on a full queue
  }

  void do_close() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
  }

  beast::tcp_stream stream_;
  const HttpServerOptions& options_;
  Dispatcher& dispatcher_;
  asio::thread_pool& body_pool_;
  beast::flat_buffer buffer_;
  std::optional<bhttp::request_parser<bhttp::string_body>> parser_;
  std::deque<Outgoing> queue_;
  bool reading_ = false;
  bool awaiting_ = false;
  bool closing_ = false;
};

}  // namespace

// ------------------------------------------------------------------------------------------------
struct HttpServer::Impl {
  Impl(HttpServerOptions o, Dispatcher& d)
      : options(std::move(o)), dispatcher(d), ioc(options.io_threads), acceptor(asio::make_strand(ioc)) {}

  void do_accept() {
    // Accept the next connection onto its own strand
    acceptor.async_accept(asio::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
      if (ec) {
        if (ec != asio::error::operation_aborted) fail(ec, "accept");
        if (!acceptor.is_open()) return;
      } else {
        std::make_shared<HttpSession>(std::move(socket), options, dispatcher, body_pool)->run();
      }
      do_accept();
    });
  }

  HttpServerOptions options;
  Dispatcher& dispatcher;
  asio::io_context ioc;
  tcp::acceptor acceptor;
  // Produces streamed response bodies (blocking storage reads) off the I/O threads. Declared after
  // ioc: tasks still queued here hold sessions, which must be destroyed while ioc exists.
  asio::thread_pool body_pool{1};
  std::vector<std::thread> threads;
  unsigned short bound_port = 0;
};

HttpServer::HttpServer(HttpServerOptions options, Dispatcher& dispatcher)
    : impl_(std::make_unique<Impl>(std::move(options), dispatcher)) {}

HttpServer::~HttpServer() { stop(); }

void HttpServer::start() {
  auto& im = *impl_;
  beast::error_code ec;
  const auto address = asio::ip::make_address(im.options.bind_address, ec);
  if (ec) throw std::runtime_error("bind address '" + im.options.bind_address + "' is not an IP address");
  const tcp::endpoint endpoint{address, im.options.port};
  im.acceptor.open(endpoint.protocol(), ec);
  if (!ec) im.acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) im.acceptor.bind(endpoint, ec);
  if (!ec) im.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec)
    throw std::runtime_error("cannot listen on " + im.options.bind_address + ":" +
                             std::to_string(im.options.port) + ": " + ec.message());
  im.bound_port = im.acceptor.local_endpoint().port();
  im.do_accept();
  const int n = im.options.io_threads < 1 ? 1 : im.options.io_threads;
  for (int i = 0; i < n; ++i) im.threads.emplace_back([&im] { im.ioc.run(); });
}

unsigned short HttpServer::port() const { return impl_->bound_port; }

void HttpServer::stop() {
  if (!impl_) return;
  auto& im = *impl_;
  // Stop the I/O threads first; then nothing else touches the acceptor and it can be closed here.
  im.ioc.stop();
  for (auto& t : im.threads)
    if (t.joinable()) t.join();
  im.threads.clear();
  im.body_pool.stop();
  im.body_pool.join();
  beast::error_code ec;
  im.acceptor.close(ec);
}

}  // namespace server::net
