#pragma once
/// @file
/// The checks of an RFC 6455 opening handshake (section 4.2.1) that a WebSocket library would
/// otherwise answer in its own words: done before the upgrade, so every refusal is RFC 9457
/// problem+json like the rest of the API. The Upgrade/Connection headers and GET are what made the
/// request an upgrade in the first place; this checks what comes after.
///   - Sec-WebSocket-Version must be 13 (else 426 Upgrade Required with `Sec-WebSocket-Version: 13`);
///   - Sec-WebSocket-Key must be the base64 of 16 bytes: 24 characters ending "==" (else 400);
///   - HTTP/1.1 and a Host header (else 400).

#include <optional>

#include "server/http/api_types.hpp"

namespace server::http {

/// The problem response for a malformed handshake, or nullopt when it may be accepted.
/// `http_version` is 10 or 11.
std::optional<ApiResponse> websocket_handshake_problem(const ApiRequest& upgrade, unsigned http_version);

}  // namespace server::http
