#pragma once
/// @file
/// Bearer-token authentication, roles and the single-operator control lease.
///
/// Tokens are looked up by their SHA-256 hex hash; the table is loaded from the persistent token
/// store at start and kept in memory (so a request never touches the database).
/// Control: one operator holds it at a time; it expires `lease_s` after the holder's last action.

#include <chrono>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "server/http/api_types.hpp"
#include "server/http/router.hpp"

namespace server::auth {

struct TokenRecord {
  std::string name;
  std::string role;         ///< "viewer" | "operator"
  std::string sha256_hex;   ///< hash of the token
};

/// The persistent side of the token table (implemented over the db).
class TokenStore {
 public:
  virtual ~TokenStore() = default;
  virtual std::vector<TokenRecord> load_all() = 0;
  virtual void add(const TokenRecord& record) = 0;
};

using SteadyNow = std::function<std::chrono::steady_clock::time_point()>;

/// Snapshot of the control lease.
struct ControlStatus {
  std::optional<std::string> holder;
  double lease_expires_in_s = 0.0;
};

class Authenticator {
 public:
  Authenticator(double lease_s, SteadyNow now = {});

  /// Adds a token (by hash) to the in-memory table. Throws std::invalid_argument for a bad role,
  /// empty name or a duplicate hash.
  void add_token(const TokenRecord& record);
  std::size_t token_count() const;

  /// The principal for an Authorization header value ("Bearer <token>"). Throws ApiError 401.
  http::Principal authenticate_header(const std::string& authorization) const;
  /// The principal for a raw token. Throws ApiError 401.
  http::Principal authenticate_token(const std::string& token) const;

  /// Router hook: sets request.principal and checks role and control (401/403/409).
  void authorize(http::ApiRequest& request, http::Access access);

  /// Takes or renews the lease for `operator_name`; throws ApiError 409 if another holds it.
  ControlStatus take_control(const std::string& operator_name);
  /// Releases it; throws ApiError 409 if another operator holds it. Releasing a free lease is fine.
  ControlStatus release_control(const std::string& operator_name);
  ControlStatus control_status() const;
  bool holds_control(const std::string& operator_name) const;

 private:
  void expire_locked() const;
  ControlStatus status_locked() const;

  double lease_s_;
  SteadyNow now_;
  mutable std::mutex mutex_;
  std::map<std::string, TokenRecord> by_hash_;
  mutable std::optional<std::string> holder_;
  mutable std::chrono::steady_clock::time_point expires_{};
};

}  // namespace server::auth
