#pragma once
/// @file
/// Input checks shared by the store's methods. Each throws db::InvalidArgument with a message
/// that names the field and quotes the offending value.

#include "db/records.hpp"

#include <nlohmann/json.hpp>

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace db::validate {

/// `value` must be one of `allowed`.
void one_of(std::string_view field, std::string_view value, std::span<const char* const> allowed);
/// [A-Za-z0-9][A-Za-z0-9_.-]{0,63}: model/gain-set lineage names, token names.
void identifier(std::string_view field, std::string_view value);
/// [a-z][a-z0-9_]{0,63}: design method names.
void method_name(std::string_view field, std::string_view value);
/// [A-Za-z][A-Za-z0-9_.]{0,63}
void channel_name(std::string_view field, std::string_view value);
/// Printable ASCII, at most 16 characters.
void unit(std::string_view field, std::string_view value);
/// Printable text of 1..max_len bytes, no control characters (actor, software version, ...).
void text(std::string_view field, std::string_view value, std::size_t max_len, bool allow_empty);
void json_object(std::string_view field, const nlohmann::json& value);
void json_array(std::string_view field, const nlohmann::json& value);
/// Channel list: valid, unique names; at most kMaxChannels.
void channels(const std::vector<ChannelSpec>& channels);
/// 64 hex digits.
void sha256_hex(std::string_view field, std::string_view value);
void page_size(std::string_view field, int value, int max);
/// Quotes a value for an error message, truncated to a readable length.
std::string quote(std::string_view value);

inline constexpr std::size_t kMaxChannels = 256;

}  // namespace db::validate

namespace db {
/// JSON to compact text; invalid UTF-8 in strings is replaced rather than thrown on.
std::string json_text(const nlohmann::json& j);
/// Parses stored JSON text (always written by json_text).
nlohmann::json parse_json(const std::string& text);
/// Wall clock, ns since the Unix epoch.
std::int64_t now_ns();
}  // namespace db
