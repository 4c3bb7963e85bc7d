#pragma once
/// @file
/// Beast types and helpers shared by the sessions of net/http_server.cpp, the one translation unit
/// that includes this (and Beast). Not for use elsewhere: the rest of the server sees http/api_types.hpp.

#include <cctype>
#include <iostream>
#include <memory>
#include <string>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "server/http/api_types.hpp"
#include "server/http/static_files.hpp"

namespace server::net::detail {

namespace beast = boost::beast;
namespace bhttp = beast::http;
namespace websocket = beast::websocket;
namespace asio = boost::asio;
using tcp = asio::ip::tcp;


/// Errors that only mean "the peer went away" are not worth a log line.
inline void fail(beast::error_code ec, const char* what) {
  if (ec == asio::error::operation_aborted || ec == websocket::error::closed ||
      ec == beast::error::timeout || ec == asio::error::eof ||
      ec == asio::error::connection_reset || ec == asio::error::broken_pipe ||
      ec == bhttp::error::end_of_stream)
    return;
  std::cerr << "bc-server: " << what << ": " << ec.message() << "\n";
}

inline http::ApiRequest to_api_request(const bhttp::request<bhttp::string_body>& req) {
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
  std::string piece;                         ///< the piece being written
};

inline Outgoing to_outgoing(const http::ApiResponse& api, unsigned version, bool keep_alive, bool head) {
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

}  // namespace server::net::detail
