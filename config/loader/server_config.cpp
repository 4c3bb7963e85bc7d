#include "config/loader/server_config.hpp"
#include "config/loader/json_text.hpp"

#include <fstream>

#include <nlohmann/json.hpp>

namespace cfg {

using nlohmann::json;

namespace {

std::string get_string(const json& doc, const char* key, const std::string& fallback) {
  auto it = doc.find(key);
  if (it == doc.end()) return fallback;
  if (!it->is_string() || it->get<std::string>().empty())
    throw ServerConfigError(key, std::string(key) + " = " + shown(*it) + ": must be a non-empty string");
  return it->get<std::string>();
}

double get_number(const json& doc, const char* key, double fallback, double min, double max) {
  auto it = doc.find(key);
  if (it == doc.end()) return fallback;
  if (!it->is_number())
    throw ServerConfigError(key, std::string(key) + " = " + shown(*it) + ": must be a number");
  const double v = it->get<double>();
  if (!(v >= min && v <= max))
    throw ServerConfigError(key, std::string(key) + " = " + shown(*it) + ": must be in [" +
                                     std::to_string(min) + ", " + std::to_string(max) + "]");
  return v;
}
// A byte count under `section`: an integer >= 0 (at most 2^62), or nullopt when absent.
std::optional<std::int64_t> get_byte_count(const json& section, const std::string& prefix, const char* key) {
  auto it = section.find(key);
  if (it == section.end()) return std::nullopt;
  const std::string name = prefix + "." + key;
  constexpr std::int64_t kMax = std::int64_t{1} << 62;
  if (!it->is_number_integer() || (it->is_number_unsigned() ? it->get<std::uint64_t>() > static_cast<std::uint64_t>(kMax)
                                                            : it->get<std::int64_t>() < 0))
    throw ServerConfigError(name, name + " = " + shown(*it) + ": must be a whole number of bytes >= 0");
  return it->get<std::int64_t>();
}
}  // namespace

void validate_rig_selector(const std::string& rig) {
  if (rig == "sim") return;
  if (rig.rfind("ethercat:", 0) == 0 && rig.size() > 9 && rig.size() <= 9 + 15 &&
      rig.find_first_of(" /\t") == std::string::npos)
    return;
  throw ServerConfigError("rig", "rig = \"" + rig + "\": must be \"sim\" or \"ethercat:<ifname>\"");
}

ServerConfig parse_server_config(const json& doc) {
  if (!doc.is_object()) throw ServerConfigError("", "server config must be a JSON object");
  static const char* known[] = {"bind",          "port",           "db",
                                "config_dir",    "web_dir",        "rig",       "rig_clock",
                                "io_threads",    "control_lease_s", "body_limit_bytes",
                                "ws_send_queue_bytes", "max_speed_rpm", "job_time_limit_s", "read_threads",
                                "allowed_origins", "tokens", "storage", "_comment"};
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    bool ok = false;
    for (const char* k : known) ok = ok || it.key() == k;
    if (!ok) throw ServerConfigError(it.key(), "unknown key '" + it.key() + "' in server config");
  }
  ServerConfig c;
  c.bind_address = get_string(doc, "bind", c.bind_address);
  c.port = static_cast<unsigned short>(get_number(doc, "port", c.port, 0, 65535));
  c.db_path = get_string(doc, "db", c.db_path);
  c.config_dir = get_string(doc, "config_dir", c.config_dir);
  c.web_dir = get_string(doc, "web_dir", c.web_dir);
  c.rig = get_string(doc, "rig", c.rig);
  validate_rig_selector(c.rig);
  c.rig_clock = get_string(doc, "rig_clock", c.rig_clock);
  if (c.rig_clock != "wall" && c.rig_clock != "virtual")
    throw ServerConfigError("rig_clock", "rig_clock = \"" + c.rig_clock + "\": must be \"wall\" or \"virtual\"");
  c.io_threads = static_cast<int>(get_number(doc, "io_threads", c.io_threads, 1, 16));
  c.control_lease_s = get_number(doc, "control_lease_s", c.control_lease_s, 1, 86400);
  c.body_limit_bytes = static_cast<std::size_t>(get_number(doc, "body_limit_bytes", static_cast<double>(c.body_limit_bytes), 1024, 64 << 20));
  c.ws_send_queue_bytes = static_cast<std::size_t>(get_number(doc, "ws_send_queue_bytes", static_cast<double>(c.ws_send_queue_bytes), 64 << 10, 256 << 20));
  // Up to the nominal speed of Table 1; the rotor's first bending mode is not known before step VI.
  c.max_speed_rpm = get_number(doc, "max_speed_rpm", c.max_speed_rpm, 1, 30000);
  c.job_time_limit_s = get_number(doc, "job_time_limit_s", c.job_time_limit_s, 0.1, 3600);
  c.read_threads = static_cast<int>(get_number(doc, "read_threads", c.read_threads, 1, 8));
  if (auto it = doc.find("allowed_origins"); it != doc.end()) {
    if (!it->is_array()) throw ServerConfigError("allowed_origins", "allowed_origins must be an array of strings");
    for (const auto& o : *it) {
      if (!o.is_string()) throw ServerConfigError("allowed_origins", "allowed_origins entry " + shown(o) + " is not a string");
      c.allowed_origins.push_back(o.get<std::string>());
    }
  }
  if (auto it = doc.find("tokens"); it != doc.end()) {
    if (!it->is_array()) throw ServerConfigError("tokens", "tokens must be an array");
    for (std::size_t i = 0; i < it->size(); ++i) {
      const auto& t = (*it)[i];
      const std::string key = "tokens[" + std::to_string(i) + "]";
      if (!t.is_object()) throw ServerConfigError(key, key + " must be an object {name, role, token}");
      ServerTokenConfig tc;
      for (const char* f : {"name", "role", "token"}) {
        auto fi = t.find(f);
        if (fi == t.end() || !fi->is_string() || fi->get<std::string>().empty())
          throw ServerConfigError(key + "." + f, key + "." + f + " must be a non-empty string");
      }
      tc.name = t["name"].get<std::string>();
      tc.role = t["role"].get<std::string>();
      tc.token = t["token"].get<std::string>();
      if (tc.role != "viewer" && tc.role != "operator")
        throw ServerConfigError(key + ".role", key + ".role = \"" + tc.role + "\": must be viewer or operator");
      if (tc.token.size() < 16)
        throw ServerConfigError(key + ".token", key + ".token: must be at least 16 characters");
      c.tokens.push_back(std::move(tc));
    }
  }
  if (auto it = doc.find("storage"); it != doc.end()) {
    if (!it->is_object()) throw ServerConfigError("storage", "storage must be an object {budget_bytes, free_floor_bytes}");
    for (auto k = it->begin(); k != it->end(); ++k) {
      if (k.key() != "budget_bytes" && k.key() != "free_floor_bytes")
        throw ServerConfigError("storage." + k.key(), "unknown key 'storage." + k.key() + "' in server config");
    }
    c.storage.budget_bytes = get_byte_count(*it, "storage", "budget_bytes");
    c.storage.free_floor_bytes = get_byte_count(*it, "storage", "free_floor_bytes");
  }
  return c;
}

ServerConfig load_server_config(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw ServerConfigError("", "cannot open server config " + file.string());
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::parse_error& e) {
    throw ServerConfigError("", file.string() + ": malformed JSON: " + e.what());
  }
  return parse_server_config(doc);
}

}  // namespace cfg
