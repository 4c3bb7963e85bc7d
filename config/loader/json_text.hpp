#pragma once
/// @file
/// How the configuration loaders quote a JSON value in an error message.

#include <string>

#include <nlohmann/json.hpp>

namespace cfg {

/// Compact JSON text of `value` for an error message: invalid UTF-8 is replaced rather than thrown
/// on (the message must never fail to build), and long values are cut to 80 characters.
inline std::string shown(const nlohmann::json& value) {
  std::string text = value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (text.size() > 80) text = text.substr(0, 77) + "...";
  return text;
}

}  // namespace cfg
