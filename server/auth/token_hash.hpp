#pragma once
/// @file
/// Token hashing (SHA-256, lower-case hex) and generation (32 random bytes from OpenSSL's CSPRNG,
/// hex-encoded). The plaintext of a token is never stored; only sha256_hex(token) is.

#include <string>

namespace server::auth {

/// Lower-case hex SHA-256 of `text` (64 characters).
std::string sha256_hex(const std::string& text);

/// A new random token: 64 hex characters (256 bits). Throws std::runtime_error if the CSPRNG fails.
std::string generate_token();

/// Compares two strings in time independent of where they differ.
bool constant_time_equal(const std::string& a, const std::string& b);

}  // namespace server::auth
