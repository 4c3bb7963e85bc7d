#pragma once
/// @file
/// One HTTP/1.1 connection (net/http_server.cpp only): reads requests in order on its own strand,
/// hands each to the Dispatcher, answers through a queue of at most `pipeline_limit` responses
/// whose write loop pops the front only in on_write (boostorg/beast#2739), upgrades /api/stream to
/// a WsSession. Streamed bodies are pulled piece by piece on the body pool and written as HTTP
/// chunks with Beast's chunk helpers; HTTP/1.0 gets the same pieces, ended by closing.

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/asio/write.hpp>

#include "server/http/problem.hpp"
#include "server/http/websocket_handshake.hpp"
#include "server/net/detail/beast_common.hpp"
#include "server/net/detail/ws_session.hpp"
#include "server/net/http_server.hpp"

namespace server::net::detail {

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
      // Malformed handshakes are refused here, as problem+json, not by Beast in plain text.
      if (auto problem = http::websocket_handshake_problem(api, req.version()))
        return enqueue(to_outgoing(*problem, req.version(), false, false));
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
      asio::async_write(stream_, bhttp::make_chunk_last(),
                        beast::bind_front_handler(&HttpSession::on_write, shared_from_this()));
      return;
    }
    out.piece = std::move(piece);
    // make_chunk frames the piece ("<hex size>\r\n" piece "\r\n"); the size text is shared by the
    // buffer sequence's copies, and the piece stays in out.piece until the write completes.
    asio::async_write(stream_, bhttp::make_chunk(asio::buffer(out.piece)), [self = shared_from_this()](beast::error_code ec, std::size_t) {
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

}  // namespace server::net::detail
