#pragma once
/// @file
/// machine.json ⇄ rt::model::MachineParameters. Each value in the file is an object
/// {"value": <SI number>, "unit": "...", "source": "measured|FEM|paper|assumption", "note": "..."};
/// a bare number is accepted too (REST bodies). Every field is required, type-checked and then
/// validated by rt::model::validate_machine_parameters; errors name the dotted key and the value.

#include <filesystem>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "rt/model/machine_parameters.hpp"

namespace cfg {

/// Thrown for any problem with a machine description; `key()` is the dotted JSON path
/// (e.g. "axial.current_stiffness_n_per_a"), `what()` says "key = value: reason".
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string key, const std::string& message)
      : std::runtime_error(message), key_(std::move(key)) {}
  const std::string& key() const noexcept { return key_; }

 private:
  std::string key_;
};

/// Parses and validates; nothing is returned unless the whole object is valid.
rt::model::MachineParameters parse_machine_parameters(const nlohmann::json& document);

/// Reads DIR/machine.json (or the given file) and parses it.
rt::model::MachineParameters load_machine_parameters(const std::filesystem::path& file_or_directory);

/// {"key": {"value": v, "unit": u}} in the same layout, re-parsable by parse_machine_parameters.
nlohmann::json machine_parameters_to_json(const rt::model::MachineParameters& parameters);

}  // namespace cfg
