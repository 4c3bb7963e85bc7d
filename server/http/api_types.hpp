#pragma once
/// @file
/// Transport-neutral request and response of the REST layer. Handlers see only these (no Beast),
/// which keeps Beast in two translation units and lets tests call handlers directly.

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace server::http {

/// Who made a request, after the bearer token was checked.
struct Principal {
  std::string name;
  std::string role;  ///< "viewer" or "operator"
  bool is_operator() const { return role == "operator"; }
};

struct ApiRequest {
  std::string method;                            ///< "GET", "POST", ...
  std::string path;                              ///< decoded path without the query, e.g. /api/runs/3
  std::map<std::string, std::string> query;      ///< decoded query parameters
  std::map<std::string, std::string> headers;    ///< lower-case names
  std::map<std::string, std::string> path_params;
  std::string body;
  std::optional<Principal> principal;            ///< set by the router's auth step

  /// Header value or empty string.
  std::string header(const std::string& lower_name) const;
  /// Query parameter or std::nullopt.
  std::optional<std::string> query_param(const std::string& name) const;
};

/// A response body produced piece by piece and sent with chunked transfer encoding, so its size
/// is not bounded by memory (CSV export of a long run).
class BodySource {
 public:
  virtual ~BodySource() = default;
  /// Replaces `out` with the next piece; returns false when the body is complete. May block on
  /// storage: the server calls it off the I/O threads, one call at a time, and asks for the next
  /// piece only after the previous one was written to the socket (memory: about one piece).
  /// Throwing aborts the response (the connection is closed mid-body, which the client sees).
  virtual bool next(std::string& out) = 0;
};

struct ApiResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;  ///< ignored when `stream` is set
  std::vector<std::pair<std::string, std::string>> headers;
  std::shared_ptr<BodySource> stream;  ///< set: body sent chunked from this source

  static ApiResponse json(int status, const std::string& body);
};

}  // namespace server::http
