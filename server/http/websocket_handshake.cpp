#include "server/http/websocket_handshake.hpp"

#include <string>

#include "server/http/problem.hpp"

namespace server::http {

namespace {

bool is_base64_of_16_bytes(const std::string& key) {
  // 16 bytes → 22 significant characters + "==" padding.
  if (key.size() != 24 || key[22] != '=' || key[23] != '=') return false;
  for (std::size_t i = 0; i < 22; ++i) {
    const char c = key[i];
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '+' || c == '/';
    if (!ok) return false;
  }
  // The last significant character carries 2 bits of data and 4 of padding: only A, Q, g, w fit.
  const char last = key[21];
  return last == 'A' || last == 'Q' || last == 'g' || last == 'w';
}

}  // namespace

std::optional<ApiResponse> websocket_handshake_problem(const ApiRequest& upgrade, unsigned http_version) {
  const std::string& path = upgrade.path;
  if (http_version < 11)
    return problem_response(400, "a WebSocket handshake needs HTTP/1.1", "", path);
  if (upgrade.header("host").empty())
    return problem_response(400, "the WebSocket handshake has no Host header", "Host", path);
  const std::string version = upgrade.header("sec-websocket-version");
  if (version != "13") {
    auto r = problem_response(426,
                              version.empty() ? "the WebSocket handshake has no Sec-WebSocket-Version (this server speaks 13)"
                                              : "Sec-WebSocket-Version '" + version + "' is not served (this server speaks 13)",
                              "Sec-WebSocket-Version", path);
    r.headers.emplace_back("Sec-WebSocket-Version", "13");
    return r;
  }
  const std::string key = upgrade.header("sec-websocket-key");
  if (key.empty()) return problem_response(400, "the WebSocket handshake has no Sec-WebSocket-Key", "Sec-WebSocket-Key", path);
  if (!is_base64_of_16_bytes(key))
    return problem_response(400, "Sec-WebSocket-Key must be the base64 of 16 bytes (24 characters ending '=='; got " +
                                     std::to_string(key.size()) + " characters)",
                            "Sec-WebSocket-Key", path);
  return std::nullopt;
}

}  // namespace server::http
