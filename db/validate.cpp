#include "db/validate.hpp"

#include "db/errors.hpp"

#include <chrono>
#include <set>

namespace db::validate {
namespace {

bool is_alnum(char ch) {
  return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9');
}

[[noreturn]] void fail(std::string_view field, std::string_view value, std::string_view rule) {
  throw InvalidArgument(std::string(field) + " " + quote(value) + " is invalid: " +
                        std::string(rule));
}

}  // namespace

std::string quote(std::string_view value) {
  std::string out = "'";
  const std::size_t n = std::min<std::size_t>(value.size(), 80);
  for (std::size_t i = 0; i < n; ++i) {
    const auto ch = static_cast<unsigned char>(value[i]);
    out += (ch >= 0x20 && ch < 0x7f) ? static_cast<char>(ch) : '?';
  }
  if (value.size() > n) out += "...";
  out += "'";
  return out;
}

void one_of(std::string_view field, std::string_view value,
            std::span<const char* const> allowed) {
  std::string list;
  for (const char* a : allowed) {
    if (value == a) return;
    if (!list.empty()) list += ", ";
    list += a;
  }
  fail(field, value, "expected one of " + list);
}

void identifier(std::string_view field, std::string_view value) {
  const char* rule = "expected 1-64 characters [A-Za-z0-9_.-], starting with a letter or digit";
  if (value.empty() || value.size() > 64 || !is_alnum(value[0])) fail(field, value, rule);
  for (char ch : value) {
    if (!is_alnum(ch) && ch != '_' && ch != '.' && ch != '-') fail(field, value, rule);
  }
}

void method_name(std::string_view field, std::string_view value) {
  const char* rule = "expected 1-64 characters [a-z0-9_], starting with a lower-case letter";
  if (value.empty() || value.size() > 64 || value[0] < 'a' || value[0] > 'z') {
    fail(field, value, rule);
  }
  for (char ch : value) {
    if (!((ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_')) {
      fail(field, value, rule);
    }
  }
}

void channel_name(std::string_view field, std::string_view value) {
  const char* rule = "expected 1-64 characters [A-Za-z0-9_.], starting with a letter";
  if (value.empty() || value.size() > 64 ||
      !((value[0] >= 'a' && value[0] <= 'z') || (value[0] >= 'A' && value[0] <= 'Z'))) {
    fail(field, value, rule);
  }
  for (char ch : value) {
    if (!is_alnum(ch) && ch != '_' && ch != '.') fail(field, value, rule);
  }
}

void unit(std::string_view field, std::string_view value) {
  if (value.size() > 16) fail(field, value, "at most 16 characters");
  for (char ch : value) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c >= 0x7f || ch == ',' || ch == '"') {
      fail(field, value, "printable ASCII without ',' or '\"' expected");
    }
  }
}

void text(std::string_view field, std::string_view value, std::size_t max_len, bool allow_empty) {
  if (value.empty() && !allow_empty) fail(field, value, "must not be empty");
  if (value.size() > max_len) {
    fail(field, value, "longer than " + std::to_string(max_len) + " bytes");
  }
  for (char ch : value) {
    if (static_cast<unsigned char>(ch) < 0x20) fail(field, value, "control characters");
  }
}

void json_object(std::string_view field, const nlohmann::json& value) {
  if (!value.is_object()) {
    throw InvalidArgument(std::string(field) + " must be a JSON object, got " +
                          std::string(value.type_name()));
  }
}

void json_array(std::string_view field, const nlohmann::json& value) {
  if (!value.is_array()) {
    throw InvalidArgument(std::string(field) + " must be a JSON array, got " +
                          std::string(value.type_name()));
  }
}

void channels(const std::vector<ChannelSpec>& list) {
  if (list.size() > kMaxChannels) {
    throw InvalidArgument("channels: " + std::to_string(list.size()) + " given, at most " +
                          std::to_string(kMaxChannels) + " allowed");
  }
  std::set<std::string_view> seen;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string field = "channels[" + std::to_string(i) + "]";
    channel_name(field + ".name", list[i].name);
    unit(field + ".unit", list[i].unit);
    if (!seen.insert(list[i].name).second) {
      throw InvalidArgument(field + ".name " + quote(list[i].name) + " is a duplicate");
    }
  }
}

void sha256_hex(std::string_view field, std::string_view value) {
  bool ok = value.size() == 64;
  for (char ch : value) {
    ok = ok && ((ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'f') || (ch >= 'A' && ch <= 'F'));
  }
  if (!ok) fail(field, value, "expected 64 hex digits (SHA-256)");
}

void page_size(std::string_view field, int value, int max) {
  if (value < 1 || value > max) {
    throw InvalidArgument(std::string(field) + " " + std::to_string(value) + " is out of range 1.." +
                          std::to_string(max));
  }
}

}  // namespace db::validate

namespace db {

std::string json_text(const nlohmann::json& j) {
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

nlohmann::json parse_json(const std::string& text) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw StorageError(std::string("stored JSON is unreadable: ") + e.what());
  }
}

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace db
