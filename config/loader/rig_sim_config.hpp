#pragma once
/// @file
/// Loader of config/rig-sim.json (the digital twin's true rig) into rt::twin::RigSimParameters.
///
/// File format: groups named like the struct members (rotor, bending, bearing_d, bearing_nd,
/// levitation_drive, torque_drive, axial_drive, motor, axial, backup, sensors, unbalance,
/// simulation); every parameter is an object {"value": <number|bool>, "source": "<where from>"}.
/// Keys starting with '_' are comments. Every parameter is required; unknown keys, a missing or
/// empty "source", a wrong type or a value out of range are rejected with RigSimConfigError,
/// whose message names the dotted key and the offending value
/// (e.g. "rig-sim.json: rotor.mass_kg.value = -1: must be > 0"). Nothing is returned on error.

#include <stdexcept>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "rt/twin/rig_sim_parameters.hpp"

namespace cfg {

class RigSimConfigError : public std::runtime_error {
 public:
  RigSimConfigError(std::string key, const std::string& message) : std::runtime_error(message), key_(std::move(key)) {}
  /// Dotted key of the offending entry, e.g. "levitation_drive.winding_resistance_ohm".
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

/// Parses and validates an already-parsed document (the server can validate request bodies too).
rt::twin::RigSimParameters rig_sim_parameters_from_json(const nlohmann::json& document);

/// Reads, parses and validates the file; I/O and JSON syntax errors are RigSimConfigError too.
rt::twin::RigSimParameters load_rig_sim_config(const std::string& path);

}  // namespace cfg
