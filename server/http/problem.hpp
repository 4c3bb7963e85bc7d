#pragma once
/// @file
/// RFC 9457 problem details for the HTTP layer. The transport's own refusals (routing, auth, body
/// limits, malformed JSON) throw ApiError; problem_from_exception maps those, JSON errors and
/// anything unknown. What the domain throws is mapped by server/api/problems.cpp, which falls back
/// to this one.

#include <exception>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "server/http/api_types.hpp"

namespace server::http {

/// An error with an HTTP status, a human detail naming the offending field and value, and the
/// field's name (empty when no single field is at fault).
class ApiError : public std::runtime_error {
 public:
  ApiError(int status, std::string detail, std::string field = {});
  int status() const { return status_; }
  const std::string& field() const { return field_; }

 private:
  int status_;
  std::string field_;
};

/// Standard reason phrase for a status code ("Unprocessable Content" for 422, ...).
const char* status_title(int status);

/// Builds the problem+json response. `instance` is the request path; `members` are RFC 9457
/// extension members added to the body (an object; the standard members cannot be replaced).
ApiResponse problem_response(int status, const std::string& detail, const std::string& field,
                             const std::string& instance, const nlohmann::json& members = nlohmann::json::object());

/// Maps an exception (ApiError, nlohmann parse/type errors, std::invalid_argument, anything else)
/// to a problem response.
ApiResponse problem_from_exception(std::exception_ptr error, const std::string& instance);

}  // namespace server::http
