#include "config/loader/machine_config.hpp"
#include "config/loader/json_text.hpp"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

namespace cfg {
namespace {

using rt::model::MachineParameters;

struct FieldSpec {
  const char* key;
  const char* unit;
  double MachineParameters::*top = nullptr;
  double rt::model::AxialBearingParameters::*axial = nullptr;
  double rt::model::BrysonDefaults::*bryson = nullptr;
};

const std::vector<FieldSpec>& top_fields() {
  static const std::vector<FieldSpec> fields = {
      {"mass_kg", "kg", &MachineParameters::mass_kg},
      {"transverse_inertia_kgm2", "kg m^2", &MachineParameters::transverse_inertia_kgm2},
      {"polar_inertia_kgm2", "kg m^2", &MachineParameters::polar_inertia_kgm2},
      {"a_m", "m", &MachineParameters::a_m},
      {"b_m", "m", &MachineParameters::b_m},
      {"c_m", "m", &MachineParameters::c_m},
      {"d_m", "m", &MachineParameters::d_m},
      {"position_stiffness_n_per_m", "N/m", &MachineParameters::position_stiffness_n_per_m},
      {"current_stiffness_n_per_a", "N/A", &MachineParameters::current_stiffness_n_per_a},
      {"current_loop_bandwidth_rad_s", "rad/s", &MachineParameters::current_loop_bandwidth_rad_s},
      {"current_loop_kp_v_per_a", "V/A", &MachineParameters::current_loop_kp_v_per_a},
      {"current_loop_ki_v_per_a_s", "V/(A s)", &MachineParameters::current_loop_ki_v_per_a_s},
      {"winding_resistance_ohm", "ohm", &MachineParameters::winding_resistance_ohm},
      {"winding_inductance_h", "H", &MachineParameters::winding_inductance_h},
      {"air_gap_m", "m", &MachineParameters::air_gap_m},
      {"backup_clearance_m", "m", &MachineParameters::backup_clearance_m},
      {"drive_current_limit_a", "A", &MachineParameters::drive_current_limit_a},
      {"sample_time_s", "s", &MachineParameters::sample_time_s},
      {"gravity_m_per_s2", "m/s^2", &MachineParameters::gravity_m_per_s2},
  };
  return fields;
}

const std::vector<FieldSpec>& axial_fields() {
  using A = rt::model::AxialBearingParameters;
  static const std::vector<FieldSpec> fields = {
      {"mass_kg", "kg", nullptr, &A::mass_kg},
      {"position_stiffness_n_per_m", "N/m", nullptr, &A::position_stiffness_n_per_m},
      {"current_stiffness_n_per_a", "N/A", nullptr, &A::current_stiffness_n_per_a},
      {"clearance_m", "m", nullptr, &A::clearance_m},
      {"current_limit_a", "A", nullptr, &A::current_limit_a},
  };
  return fields;
}

const std::vector<FieldSpec>& bryson_fields() {
  using B = rt::model::BrysonDefaults;
  static const std::vector<FieldSpec> fields = {
      {"max_output_deviation_m", "m", nullptr, nullptr, &B::max_output_deviation_m},
      {"max_input_a", "A", nullptr, nullptr, &B::max_input_a},
      {"integral_weight", "1/(m s)^2", nullptr, nullptr,
       &B::integral_weight},
      {"integrator_gain_s", "s", nullptr, nullptr, &B::integrator_gain_s},
      {"observer_speed_factor", "1", nullptr, nullptr, &B::observer_speed_factor},
  };
  return fields;
}

/// Reads one numeric field: a number, or {"value": number, "unit": "...", ...}.
double read_number(const nlohmann::json& object, const std::string& prefix, const FieldSpec& spec) {
  const std::string key = prefix + spec.key;
  if (!object.contains(spec.key)) throw ConfigError(key, key + ": missing (expected a number in " + spec.unit + ")");
  const nlohmann::json& entry = object.at(spec.key);
  const nlohmann::json* number = &entry;
  if (entry.is_object()) {
    if (!entry.contains("value")) throw ConfigError(key, key + " = " + shown(entry) + ": object without \"value\"");
    number = &entry.at("value");
    if (entry.contains("unit")) {
      const auto& unit = entry.at("unit");
      if (!unit.is_string() || unit.get<std::string>() != spec.unit) {
        throw ConfigError(key, key + ".unit = " + shown(unit) + ": must be \"" + spec.unit + "\" (SI)");
      }
    }
  }
  if (!number->is_number()) {
    throw ConfigError(key, key + " = " + shown(*number) + ": must be a number in " + spec.unit);
  }
  const double value = number->get<double>();
  if (!std::isfinite(value)) throw ConfigError(key, key + " = " + shown(*number) + ": must be finite");
  return value;
}

void reject_unknown_keys(const nlohmann::json& object, const std::string& prefix, const std::vector<FieldSpec>& fields,
                         const std::set<std::string>& extra) {
  for (const auto& [name, value] : object.items()) {
    bool known = extra.count(name) > 0;
    for (const auto& spec : fields) known = known || name == spec.key;
    if (!known) throw ConfigError(prefix + name, prefix + name + " = " + shown(value) + ": unknown key");
  }
}

const nlohmann::json& require_object(const nlohmann::json& document, const std::string& key) {
  if (!document.contains(key)) throw ConfigError(key, key + ": missing (expected an object)");
  const auto& object = document.at(key);
  if (!object.is_object()) throw ConfigError(key, key + " = " + shown(object) + ": must be an object");
  return object;
}

}  // namespace

MachineParameters parse_machine_parameters(const nlohmann::json& document) {
  if (!document.is_object()) throw ConfigError("", "machine description = " + shown(document) + ": must be an object");
  reject_unknown_keys(document, "", top_fields(), {"description", "axial", "bryson"});
  MachineParameters parameters;
  for (const auto& spec : top_fields()) parameters.*(spec.top) = read_number(document, "", spec);

  const auto& axial = require_object(document, "axial");
  reject_unknown_keys(axial, "axial.", axial_fields(), {"description"});
  for (const auto& spec : axial_fields()) parameters.axial.*(spec.axial) = read_number(axial, "axial.", spec);

  const auto& bryson = require_object(document, "bryson");
  reject_unknown_keys(bryson, "bryson.", bryson_fields(), {"description"});
  for (const auto& spec : bryson_fields()) parameters.bryson.*(spec.bryson) = read_number(bryson, "bryson.", spec);

  const auto issues = rt::model::validate_machine_parameters(parameters);
  if (!issues.empty()) throw ConfigError(issues.front().field, rt::model::describe_issues(issues));
  return parameters;
}

MachineParameters load_machine_parameters(const std::filesystem::path& file_or_directory) {
  std::filesystem::path file = file_or_directory;
  if (std::filesystem::is_directory(file)) file /= "machine.json";
  std::ifstream stream(file);
  if (!stream) throw ConfigError("", file.string() + ": cannot be opened");
  nlohmann::json document;
  try {
    document = nlohmann::json::parse(stream, nullptr, true, /*ignore_comments=*/false);
  } catch (const nlohmann::json::parse_error& error) {
    throw ConfigError("", file.string() + ": not valid JSON: " + error.what());
  }
  try {
    return parse_machine_parameters(document);
  } catch (const ConfigError& error) {
    throw ConfigError(error.key(), file.string() + ": " + error.what());
  }
}

nlohmann::json machine_parameters_to_json(const MachineParameters& parameters) {
  auto entry = [](double value, const char* unit) { return nlohmann::json{{"value", value}, {"unit", unit}}; };
  nlohmann::json document = nlohmann::json::object();
  for (const auto& spec : top_fields()) document[spec.key] = entry(parameters.*(spec.top), spec.unit);
  for (const auto& spec : axial_fields()) document["axial"][spec.key] = entry(parameters.axial.*(spec.axial), spec.unit);
  for (const auto& spec : bryson_fields()) {
    document["bryson"][spec.key] = entry(parameters.bryson.*(spec.bryson), spec.unit);
  }
  return document;
}

}  // namespace cfg
