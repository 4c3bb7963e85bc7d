#pragma once
/// @file
/// Transport-neutral request and response of the REST layer. Handlers see only these (no Beast),
/// which keeps Beast in two translation units and lets tests call handlers directly.

#include <map>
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

struct ApiResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;

  static ApiResponse json(int status, const std::string& body);
};

}  // namespace server::http
