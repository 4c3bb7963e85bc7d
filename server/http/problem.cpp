#include "server/http/problem.hpp"

#include <iostream>

#include <nlohmann/json.hpp>


namespace server::http {

ApiError::ApiError(int status, std::string detail, std::string field)
    : std::runtime_error(std::move(detail)), status_(status), field_(std::move(field)) {}

const char* status_title(int status) {
  switch (status) {
    case 200: return "OK";
    case 201: return "Created";
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 408: return "Request Timeout";
    case 409: return "Conflict";
    case 413: return "Content Too Large";
    case 415: return "Unsupported Media Type";
    case 422: return "Unprocessable Content";
    case 426: return "Upgrade Required";
    case 429: return "Too Many Requests";
    case 431: return "Request Header Fields Too Large";
    case 500: return "Internal Server Error";
    case 503: return "Service Unavailable";
    case 504: return "Gateway Timeout";
    default: return "Error";
  }
}

namespace {
// Details and fields echo client input; a 900 KB string in a body must not come back 900 KB long.
constexpr std::size_t kMaxEchoBytes = 1000;
std::string bounded(const std::string& text) {
  if (text.size() <= kMaxEchoBytes) return text;
  return text.substr(0, kMaxEchoBytes) + "... (" + std::to_string(text.size()) + " bytes)";
}
}  // namespace

ApiResponse problem_response(int status, const std::string& detail, const std::string& field,
                             const std::string& instance, const nlohmann::json& members) {
  nlohmann::json body = members.is_object() ? members : nlohmann::json::object();
  body.update(nlohmann::json{{"type", "about:blank"},
                             {"status", status},
                             {"title", status_title(status)},
                             {"detail", bounded(detail)},
                             {"instance", bounded(instance)}});
  if (!field.empty()) body["field"] = bounded(field);
  ApiResponse r;
  r.status = status;
  r.content_type = "application/problem+json";
  // Replace invalid UTF-8 from client input echoed in details instead of throwing.
  r.body = body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (status == 401) r.headers.emplace_back("WWW-Authenticate", "Bearer");
  return r;
}

ApiResponse problem_from_exception(std::exception_ptr error, const std::string& instance) {
  try {
    std::rethrow_exception(error);
  } catch (const ApiError& e) {
    return problem_response(e.status(), e.what(), e.field(), instance);
  } catch (const nlohmann::json::parse_error& e) {
    return problem_response(400, std::string("malformed JSON body: ") + e.what(), "", instance);
  } catch (const nlohmann::json::type_error& e) {
    return problem_response(400, std::string("wrong JSON type: ") + e.what(), "", instance);
  } catch (const nlohmann::json::exception& e) {
    return problem_response(400, std::string("invalid JSON: ") + e.what(), "", instance);
  } catch (const std::invalid_argument& e) {
    return problem_response(422, e.what(), "", instance);
  } catch (const std::exception& e) {
    std::cerr << "bc-server: internal error on " << instance << ": " << e.what() << "\n";
    return problem_response(500, std::string("internal error: ") + e.what(), "", instance);
  } catch (...) {
    std::cerr << "bc-server: unknown internal error on " << instance << "\n";
    return problem_response(500, "internal error", "", instance);
  }
}

}  // namespace server::http
