#include "server/http/json_body.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "server/http/problem.hpp"

namespace server::http {

using nlohmann::json;

namespace {
std::string shown(const json& value) {
  std::string s = value.dump(-1, ' ', false, json::error_handler_t::replace);
  if (s.size() > 64) s = s.substr(0, 61) + "...";
  return s;
}

std::string format_number(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}
}  // namespace

json parse_json_limited(const std::string& text, int max_depth) {
  // The callback parser reports the nesting depth of every token; refusing past the limit bounds
  // both memory and any later recursion over the document.
  json::parser_callback_t limit = [max_depth](int depth, json::parse_event_t, json&) {
    if (depth > max_depth)
      throw ApiError(400, "JSON nested deeper than " + std::to_string(max_depth) + " levels");
    return true;
  };
  try {
    return json::parse(text, limit);
  } catch (const json::parse_error& e) {
    throw ApiError(400, std::string("malformed JSON: ") + e.what());
  }
}

json parse_json_object_body(const ApiRequest& request) {
  std::string content_type = request.header("content-type");
  const auto semicolon = content_type.find(';');
  if (semicolon != std::string::npos) content_type.resize(semicolon);
  while (!content_type.empty() && content_type.back() == ' ') content_type.pop_back();
  for (auto& c : content_type) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (request.body.empty()) return json::object();
  if (content_type != "application/json")
    throw ApiError(415, "Content-Type must be application/json (got '" +
                            request.header("content-type") + "')");
  json body = parse_json_limited(request.body);
  if (!body.is_object()) throw ApiError(400, "request body must be a JSON object");
  return body;
}

std::optional<double> optional_number(const json& object, const std::string& field) {
  auto it = object.find(field);
  if (it == object.end() || it->is_null()) return std::nullopt;
  if (!it->is_number())
    throw ApiError(400, "field '" + field + "' must be a number (got " + shown(*it) + ")", field);
  const double v = it->get<double>();
  if (!std::isfinite(v)) throw ApiError(422, "field '" + field + "' must be finite", field);
  return v;
}

double required_number(const json& object, const std::string& field) {
  auto v = optional_number(object, field);
  if (!v) throw ApiError(400, "field '" + field + "' is required", field);
  return *v;
}

void check_range(const std::string& field, double value, double min, double max) {
  if (!(value >= min && value <= max))
    throw ApiError(422,
                   "field '" + field + "' must be in [" + format_number(min) + ", " +
                       format_number(max) + "] (got " + format_number(value) + ")",
                   field);
}

std::optional<long long> optional_id(const json& object, const std::string& field) {
  auto it = object.find(field);
  if (it == object.end() || it->is_null()) return std::nullopt;
  if (!it->is_number_integer())
    throw ApiError(400, "field '" + field + "' must be an integer id (got " + shown(*it) + ")",
                   field);
  if (it->is_number_unsigned() && it->get<unsigned long long>() > static_cast<unsigned long long>(INT64_MAX))
    throw ApiError(422, "field '" + field + "' is out of range (got " + shown(*it) + ")", field);
  const long long v = it->get<long long>();
  if (v <= 0) throw ApiError(422, "field '" + field + "' must be > 0 (got " + std::to_string(v) + ")", field);
  return v;
}

std::optional<std::string> optional_string(const json& object, const std::string& field) {
  auto it = object.find(field);
  if (it == object.end() || it->is_null()) return std::nullopt;
  if (!it->is_string())
    throw ApiError(400, "field '" + field + "' must be a string (got " + shown(*it) + ")", field);
  return it->get<std::string>();
}

void reject_unknown_fields(const json& object, std::initializer_list<const char*> allowed) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    bool ok = false;
    for (const char* name : allowed) ok = ok || it.key() == name;
    if (!ok) {
      std::string list;
      for (const char* name : allowed) list += (list.empty() ? "" : ", ") + std::string(name);
      throw ApiError(400, "unknown field '" + it.key() + "' (allowed: " + list + ")", it.key());
    }
  }
}

void reject_unknown_query(const ApiRequest& request, std::initializer_list<const char*> allowed) {
  for (const auto& [name, value] : request.query) {
    bool ok = false;
    for (const char* a : allowed) ok = ok || name == a;
    if (!ok) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      throw ApiError(400, "unknown query parameter '" + name + "' (allowed: " + (list.empty() ? "none" : list) + ")",
                     name);
    }
  }
}

long long parse_path_id(const ApiRequest& request, const std::string& param) {
  const auto it = request.path_params.find(param);
  const std::string text = it == request.path_params.end() ? "" : it->second;
  long long v = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc{} || end != text.data() + text.size() || v <= 0)
    throw ApiError(404, "no resource with " + param + " '" + text + "'", param);
  return v;
}

long long parse_query_int(const std::string& field, const std::string& text, long long min,
                          long long max) {
  long long v = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc{} || end != text.data() + text.size())
    throw ApiError(400, "query parameter '" + field + "' must be an integer (got '" + text + "')",
                   field);
  if (v < min || v > max)
    throw ApiError(422, "query parameter '" + field + "' must be in [" + std::to_string(min) + ", " +
                            std::to_string(max) + "] (got " + text + ")",
                   field);
  return v;
}

double parse_query_double(const std::string& field, const std::string& text) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v))
    throw ApiError(400, "query parameter '" + field + "' must be a number (got '" + text + "')",
                   field);
  return v;
}

}  // namespace server::http
