#pragma once
/// @file
/// The one place that turns what a request handler throws into an RFC 9457 problem response:
///
///   app::FieldError          422 (invalid) or 400 (malformed), with `field`
///   app::NotFound            404          app::Busy, app::WrongState   409
///   app::Rejected            422          app::Unavailable             503
///   rt::design::DesignError  422 with its field
///   cfg::ConfigError         422 with the dotted key
///   db::NotFound 404, db::Conflict 409, db::StorageError 503 (logged)
///   http::ApiError, JSON parse/type errors and anything else: http::problem_from_exception
///   (its status; 400; 500, logged)

#include <exception>
#include <string>

#include "server/http/api_types.hpp"

namespace server::api {

http::ApiResponse problem_for(std::exception_ptr error, const std::string& instance);

}  // namespace server::api
