#pragma once
/// @file
/// RFC 9457 problem details. Handlers throw ApiError; exactly one place (problem_from_exception)
/// turns any exception into an application/problem+json response.

#include <exception>
#include <stdexcept>
#include <string>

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

/// Builds the problem+json response. `instance` is the request path.
ApiResponse problem_response(int status, const std::string& detail, const std::string& field,
                             const std::string& instance);

/// Maps the current exception (ApiError, nlohmann parse/type errors, std::invalid_argument,
/// std::out_of_range, anything else) to a problem response. Call inside a catch block.
ApiResponse problem_from_exception(std::exception_ptr error, const std::string& instance);

}  // namespace server::http
