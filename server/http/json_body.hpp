#pragma once
/// @file
/// Request-body JSON: content-type check (415), depth limit (400), object check, and typed field
/// accessors whose errors name the field and the offending value (400 wrong type / missing,
/// 422 out of range).

#include <optional>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "server/http/api_types.hpp"

namespace server::http {

inline constexpr int kMaxJsonDepth = 32;

/// Parses `text` as JSON with at most `max_depth` levels of nesting. Throws ApiError 400.
nlohmann::json parse_json_limited(const std::string& text, int max_depth = kMaxJsonDepth);

/// Parses the request body: requires Content-Type application/json (415) and a JSON object (400).
/// An empty body is read as {} so that POSTs without parameters work with or without a body.
nlohmann::json parse_json_object_body(const ApiRequest& request);

/// Number field: std::nullopt when absent (or null); ApiError 400 when not a number.
std::optional<double> optional_number(const nlohmann::json& object, const std::string& field);
/// Number field that must be present.
double required_number(const nlohmann::json& object, const std::string& field);
/// Throws ApiError 422 unless min <= value <= max.
void check_range(const std::string& field, double value, double min, double max);
/// Integer id field (> 0): std::nullopt when absent.
std::optional<long long> optional_id(const nlohmann::json& object, const std::string& field);
std::optional<std::string> optional_string(const nlohmann::json& object, const std::string& field);
/// Rejects members not in `allowed` (400 naming the member) so typos are not silently ignored.
void reject_unknown_fields(const nlohmann::json& object, std::initializer_list<const char*> allowed);

/// Rejects query parameters not in `allowed` (400 naming the parameter): a misspelt filter
/// (`?knd=trip`) would otherwise silently return everything.
void reject_unknown_query(const ApiRequest& request, std::initializer_list<const char*> allowed);

/// Parses a positive integer id from a path parameter or query value (404 for a path id that is
/// not a number, since no such resource can exist; 400 for a query value).
long long parse_path_id(const ApiRequest& request, const std::string& param);
long long parse_query_int(const std::string& field, const std::string& text, long long min,
                          long long max);
double parse_query_double(const std::string& field, const std::string& text);

}  // namespace server::http
