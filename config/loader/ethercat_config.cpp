#include "config/loader/ethercat_config.hpp"
#include "config/loader/json_text.hpp"

#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

namespace cfg {
namespace {
using json = nlohmann::json;
using rt::bus::ethercat::EthercatConfig;
using rt::bus::ethercat::SlaveConfig;

std::uint64_t unsigned_value(const json& v, const std::string& key, std::uint64_t max) {
  std::uint64_t value = 0;
  if (v.is_number_unsigned()) {
    value = v.get<std::uint64_t>();
  } else if (v.is_number_integer()) {
    if (v.get<std::int64_t>() < 0) throw EthercatConfigError(key, key + " = " + shown(v) + ": must not be negative");
    value = static_cast<std::uint64_t>(v.get<std::int64_t>());
  } else if (v.is_string()) {
    const std::string s = v.get<std::string>();
    std::size_t used = 0;
    try {
      value = std::stoull(s, &used, 0);  // accepts 0x... and decimal
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != s.size() || s[0] == '-') {
      throw EthercatConfigError(key, key + " = " + shown(v) + ": not an unsigned integer");
    }
  } else {
    throw EthercatConfigError(key, key + " = " + shown(v) + ": must be an unsigned integer or a \"0x...\" string");
  }
  if (value > max) throw EthercatConfigError(key, key + " = " + shown(v) + ": larger than " + std::to_string(max));
  return value;
}

void check_keys(const json& object, const std::string& where, std::initializer_list<const char*> allowed) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    if (!it.key().empty() && it.key()[0] == '_') continue;  // "_notes" and other comments
    bool ok = false;
    for (const char* a : allowed) ok = ok || it.key() == a;
    const std::string key = where.empty() ? it.key() : where + "." + it.key();
    if (!ok) throw EthercatConfigError(key, "unknown key '" + key + "' in ethercat config");
  }
}

template <typename T>
void read(const json& object, const char* name, const std::string& prefix, T& target) {
  const auto it = object.find(name);
  if (it == object.end()) return;  // keeps the default
  target = static_cast<T>(unsigned_value(*it, prefix + name, std::numeric_limits<T>::max()));
}
}  // namespace

EthercatConfig parse_ethercat_config(const json& doc) {
  if (!doc.is_object()) throw EthercatConfigError("", "ethercat config must be a JSON object");
  check_keys(doc, "", {"cycle_us", "receive_timeout_us", "consecutive_failures_to_trip", "bring_up_timeout_ms",
                       "frame_timeout_us", "watchdog_ms", "logical_base", "slaves"});
  EthercatConfig c;
  read(doc, "cycle_us", "", c.cycle_us);
  read(doc, "receive_timeout_us", "", c.receive_timeout_us);
  read(doc, "consecutive_failures_to_trip", "", c.consecutive_failures_to_trip);
  read(doc, "bring_up_timeout_ms", "", c.bring_up_timeout_ms);
  read(doc, "frame_timeout_us", "", c.frame_timeout_us);
  read(doc, "watchdog_ms", "", c.watchdog_ms);
  read(doc, "logical_base", "", c.logical_base);
  const auto slaves = doc.find("slaves");
  if (slaves == doc.end() || !slaves->is_array()) throw EthercatConfigError("slaves", "slaves must be an array of slave objects");
  for (std::size_t i = 0; i < slaves->size(); ++i) {
    const json& s = (*slaves)[i];
    const std::string where = "slaves[" + std::to_string(i) + "]";
    if (!s.is_object()) throw EthercatConfigError(where, where + " must be an object");
    check_keys(s, where, {"name", "role", "vendor_id", "product_code", "revision", "serial", "output_bytes",
                          "input_bytes", "sm2_start", "sm3_start"});
    for (const char* required : {"name", "role", "vendor_id", "product_code", "revision", "output_bytes", "input_bytes"}) {
      if (!s.contains(required)) throw EthercatConfigError(where + "." + required, where + "." + required + " is missing");
    }
    SlaveConfig sc;
    if (!s["name"].is_string() || s["name"].get<std::string>().empty()) {
      throw EthercatConfigError(where + ".name", where + ".name = " + shown(s["name"]) + ": must be a non-empty string");
    }
    sc.name = s["name"].get<std::string>();
    if (!s["role"].is_string() || !rt::bus::ethercat::parse_role(s["role"].get<std::string>(), sc.role)) {
      throw EthercatConfigError(where + ".role", where + ".role = " + shown(s["role"]) +
                                                    ": must be sensor, axial, levitation_d, levitation_nd, torque_d or torque_nd");
    }
    const std::string p = where + ".";
    read(s, "vendor_id", p, sc.vendor_id);
    read(s, "product_code", p, sc.product_code);
    read(s, "revision", p, sc.revision);
    read(s, "serial", p, sc.serial);
    read(s, "output_bytes", p, sc.output_bytes);
    read(s, "input_bytes", p, sc.input_bytes);
    read(s, "sm2_start", p, sc.sm2_start);
    read(s, "sm3_start", p, sc.sm3_start);
    c.slaves.push_back(sc);
  }
  const std::string problem = rt::bus::ethercat::validate(c);
  if (!problem.empty()) {
    const std::string key = problem.substr(0, problem.find(':'));
    throw EthercatConfigError(key, "ethercat config: " + problem);
  }
  return c;
}

EthercatConfig load_ethercat_config(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw EthercatConfigError("", "cannot open ethercat config " + file.string());
  json doc;
  try {
    in >> doc;
  } catch (const json::parse_error& e) {
    throw EthercatConfigError("", file.string() + ": malformed JSON: " + e.what());
  }
  return parse_ethercat_config(doc);
}

}  // namespace cfg
