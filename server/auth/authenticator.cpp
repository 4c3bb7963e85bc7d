#include "server/auth/authenticator.hpp"

#include <cctype>
#include <stdexcept>

#include "server/auth/token_hash.hpp"
#include "server/http/problem.hpp"

namespace server::auth {

using http::ApiError;

Authenticator::Authenticator(double lease_s, SteadyNow now) : lease_s_(lease_s), now_(std::move(now)) {
  if (!(lease_s_ > 0.0)) throw std::invalid_argument("control_lease_s must be > 0 (got " + std::to_string(lease_s) + ")");
  if (!now_) now_ = [] { return std::chrono::steady_clock::now(); };
}

void Authenticator::add_token(const TokenRecord& record) {
  if (record.role != "viewer" && record.role != "operator")
    throw std::invalid_argument("token role must be 'viewer' or 'operator' (got '" + record.role + "')");
  if (record.name.empty()) throw std::invalid_argument("token name must not be empty");
  if (record.sha256_hex.size() != 64) throw std::invalid_argument("token hash must be 64 hex characters");
  std::lock_guard lock(mutex_);
  if (by_hash_.count(record.sha256_hex))
    throw std::invalid_argument("token for '" + record.name + "' duplicates an existing token");
  by_hash_[record.sha256_hex] = record;
}

std::size_t Authenticator::token_count() const {
  std::lock_guard lock(mutex_);
  return by_hash_.size();
}

http::Principal Authenticator::authenticate_token(const std::string& token) const {
  if (token.empty()) throw ApiError(401, "missing bearer token");
  const std::string hash = sha256_hex(token);
  std::lock_guard lock(mutex_);
  auto it = by_hash_.find(hash);
  if (it == by_hash_.end()) throw ApiError(401, "unknown or revoked token");
  return {it->second.name, it->second.role};
}

http::Principal Authenticator::authenticate_header(const std::string& authorization) const {
  if (authorization.empty()) throw ApiError(401, "missing Authorization: Bearer <token> header");
  const std::string scheme = authorization.substr(0, 7);
  std::string lower;
  for (char c : scheme) lower.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  if (lower != "bearer ") throw ApiError(401, "Authorization header must use the Bearer scheme");
  std::string token = authorization.substr(7);
  while (!token.empty() && token.front() == ' ') token.erase(token.begin());
  while (!token.empty() && token.back() == ' ') token.pop_back();
  return authenticate_token(token);
}

void Authenticator::authorize(http::ApiRequest& request, http::Access access) {
  request.principal = authenticate_header(request.header("authorization"));
  if (access == http::Access::viewer) return;
  if (!request.principal->is_operator())
    throw ApiError(403, "this action needs the operator role; '" + request.principal->name +
                            "' is a " + request.principal->role);
  if (access == http::Access::operator_role) return;
  std::lock_guard lock(mutex_);
  expire_locked();
  if (!holder_)
    throw ApiError(409, "take control first (POST /api/control/take)");
  if (*holder_ != request.principal->name)
    throw ApiError(409, "control is held by operator '" + *holder_ + "'");
  expires_ = now_() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                          std::chrono::duration<double>(lease_s_));
}

void Authenticator::expire_locked() const {
  if (holder_ && now_() >= expires_) holder_.reset();
}

ControlStatus Authenticator::status_locked() const {
  ControlStatus s;
  s.holder = holder_;
  if (holder_) s.lease_expires_in_s = std::chrono::duration<double>(expires_ - now_()).count();
  return s;
}

ControlStatus Authenticator::take_control(const std::string& operator_name) {
  std::lock_guard lock(mutex_);
  expire_locked();
  if (holder_ && *holder_ != operator_name)
    throw ApiError(409, "control is held by operator '" + *holder_ + "' for another " +
                            std::to_string(static_cast<int>(
                                std::chrono::duration<double>(expires_ - now_()).count() + 0.5)) +
                            " s");
  holder_ = operator_name;
  expires_ = now_() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                          std::chrono::duration<double>(lease_s_));
  return status_locked();
}

ControlStatus Authenticator::release_control(const std::string& operator_name) {
  std::lock_guard lock(mutex_);
  expire_locked();
  if (holder_ && *holder_ != operator_name)
    throw ApiError(409, "control is held by operator '" + *holder_ + "'; only they can release it");
  holder_.reset();
  return status_locked();
}

ControlStatus Authenticator::control_status() const {
  std::lock_guard lock(mutex_);
  expire_locked();
  return status_locked();
}

bool Authenticator::holds_control(const std::string& operator_name) const {
  std::lock_guard lock(mutex_);
  expire_locked();
  return holder_ && *holder_ == operator_name;
}

}  // namespace server::auth
