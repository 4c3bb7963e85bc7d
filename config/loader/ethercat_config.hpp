#pragma once
/// @file
/// config/ethercat.json -> rt::bus::ethercat::EthercatConfig. Unknown keys are errors; every error
/// names the key (e.g. "slaves[2].vendor_id") and the offending value. Integers may be JSON numbers
/// or "0x..." strings. After parsing, rt::bus::ethercat::validate() checks the layout against the
/// process image. (Consumers link rt_bus_ethercat as well as cfg.)

#include <filesystem>
#include <stdexcept>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "rt/bus/ethercat/config.hpp"

namespace cfg {

class EthercatConfigError : public std::runtime_error {
 public:
  EthercatConfigError(std::string key, const std::string& message) : std::runtime_error(message), key_(std::move(key)) {}
  const std::string& key() const noexcept { return key_; }

 private:
  std::string key_;
};

rt::bus::ethercat::EthercatConfig parse_ethercat_config(const nlohmann::json& document);
rt::bus::ethercat::EthercatConfig load_ethercat_config(const std::filesystem::path& file);

}  // namespace cfg
