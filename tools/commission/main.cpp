// commission: steps I-V of the paper and its rotation test from the command line, JSON on stdout.
#include <filesystem>
#include <iostream>

#include "config/loader/design_json.hpp"
#include "config/loader/machine_config.hpp"
#include "config/loader/rig_sim_config.hpp"
#include "rt/design/analysis.hpp"
#include "rt/design/axial_pid.hpp"
#include "rt/design/design_error.hpp"
#include "rt/design/gain_set_conversion.hpp"
#include "tools/commission/command_line.hpp"
#include "tools/commission/identification_step.hpp"
#include "tools/commission/resting_rotor_check.hpp"
#include "tools/commission/twin_experiments.hpp"
#include "tools/commission/twin_frf.hpp"

namespace {

nlohmann::json poles_json(const std::vector<std::complex<double>>& poles) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& z : poles) out.push_back({{"re", z.real()}, {"im", z.imag()}});
  return out;
}

/// A bad override value is a usage error (exit 2), not a configuration or design failure.
class OptionValueError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

rt::design::RadialDesign design_from_options(const rt::model::MachineParameters& parameters,
                                             const commission::Options& options) {
  nlohmann::json body = {{"method", options.method}};
  if (options.max_output_deviation_m) body["max_output_deviation_m"] = *options.max_output_deviation_m;
  if (options.max_input_a) body["max_input_a"] = *options.max_input_a;
  if (options.integral_weight) body["integral_weight"] = *options.integral_weight;
  if (options.integrator_gain_s) body["integrator_gain_s"] = *options.integrator_gain_s;
  if (options.observer_factor) body["observer_factor"] = *options.observer_factor;
  if (options.observer_method) body["observer_method"] = *options.observer_method;
  if (options.observer_process_noise_a) body["observer_process_noise_a"] = *options.observer_process_noise_a;
  if (options.observer_sensor_noise_m) body["observer_sensor_noise_m"] = *options.observer_sensor_noise_m;
  if (options.speed_rad_s) body["speed_rad_s"] = *options.speed_rad_s;
  if (options.placement_method) body["placement_method"] = *options.placement_method;
  if (options.observer_placement_method) body["observer_placement_method"] = *options.observer_placement_method;
  if (!options.poles.empty()) body["poles"] = poles_json(options.poles);
  if (!options.observer_poles.empty()) body["observer_poles"] = poles_json(options.observer_poles);
  rt::design::RadialDesignRequest request;
  try {
    request = cfg::parse_radial_design_request(body, parameters);
  } catch (const cfg::ConfigError& error) {
    throw OptionValueError(error.what());
  }
  try {
    return rt::design::design_radial(parameters, request);
  } catch (const rt::design::DesignError& error) {
    const bool bad_value = error.code() == rt::design::DesignErrorCode::invalid_input ||
                           error.code() == rt::design::DesignErrorCode::non_finite;
    if (bad_value) throw OptionValueError(error.what());
    throw;
  }
}

nlohmann::json resting_rotor_json(const rt::design::RadialDesign& design) {
  const commission::RestingRotorCheck check = commission::resting_rotor_check(design);
  return {{"current_loop_gain_eigenvalues", cfg::complex_vector_to_json(Eigen::Map<const Eigen::VectorXcd>(
                                                check.eigenvalues.data(), static_cast<Eigen::Index>(check.eigenvalues.size())))},
          {"max_real", check.max_real},
          {"controller_spectral_radius", check.controller_spectral_radius},
          {"runs_away", check.runs_away}};
}

/// The design's inputs and verdict without its matrices (steps liftup and rotate).
nlohmann::json design_summary(const rt::design::RadialDesign& design) {
  nlohmann::json full = cfg::radial_design_to_json(design);
  return {{"method", full["method"]},
          {"inputs", full["inputs"]},
          {"closed_loop_poles", full["closed_loop_poles"]},
          {"observer_poles", full["observer_poles"]},
          {"spectral_radius", full["spectral_radius"]},
          {"observer_spectral_radius", full["observer_spectral_radius"]},
          {"resting_rotor", resting_rotor_json(design)}};
}

nlohmann::json run_on_loop(const rt::model::MachineParameters& parameters, const rt::design::RadialDesign& design,
                           const commission::Options& options) {
  const std::string rig_path =
      options.rig_sim_path.value_or((std::filesystem::path(options.config_dir) / "rig-sim.json").string());
  const rt::twin::RigSimParameters rig = cfg::load_rig_sim_config(rig_path);
  const commission::ControllerUnderTest controller{
      rt::design::to_radial_gain_set(design),
      rt::design::to_axial_pid_gains(rt::design::design_axial_pid(parameters.axial), parameters.sample_time_s)};
  nlohmann::json out = {{"design", design_summary(design)}, {"rig_sim", rig_path}};
  if (options.step == "liftup") {
    rt::loop::LiftupOptions lift;
    lift.profile = options.profile == "ramp" ? rt::control::LiftProfile::ramp : rt::control::LiftProfile::step;
    if (options.ramp_s) lift.ramp_time_s = *options.ramp_s;
    if (options.duration_s) lift.duration_s = *options.duration_s;
    const auto plant = options.plant == "twin" ? commission::LiftupPlant::twin : commission::LiftupPlant::design_model;
    const rt::loop::LiftupResult result = commission::run_liftup_on(plant, parameters, rig, controller, lift);
    if (!options.trace_path.empty()) commission::write_liftup_csv(options.trace_path, result.traces);
    out["plant"] = options.plant == "twin" ? "twin" : "design_model";
    out["liftup"] = commission::liftup_json(result);
    return out;
  }
  if (options.step == "identify") {
    commission::IdentificationOptions identify;
    if (options.f_min_hz) identify.f_min_hz = *options.f_min_hz;
    if (options.f_max_hz) identify.f_max_hz = *options.f_max_hz;
    if (options.points) identify.points = *options.points;
    if (options.hold_s) identify.hold_s = *options.hold_s;
    out["identification"] = commission::run_identification(parameters, rig, controller, identify);
    return out;
  }
  commission::RotationOptions rotation;
  rotation.speeds_rpm = options.speeds_rpm;
  rotation.revolutions = options.revolutions;
  if (options.hold_s) rotation.hold_s = *options.hold_s;
  rotation.trace_path = options.trace_path;
  out["rotation"] = commission::run_rotation(parameters, rig, controller, rotation);
  return out;
}

nlohmann::json run(const commission::Options& options) {
  if (options.step == "twin-frf") {
    const std::string rig_path =
        options.rig_sim_path.value_or((std::filesystem::path(options.config_dir) / "rig-sim.json").string());
    return commission::twin_frf_json(rig_path, options.frequencies_hz, options.latency_cycles);
  }
  const auto parameters = cfg::load_machine_parameters(options.config_dir);
  if (options.step == "model") return cfg::model_to_json(parameters, options.speed_rad_s.value_or(0.0));
  const rt::design::RadialDesign design = design_from_options(parameters, options);
  if (options.step == "liftup" || options.step == "rotate" || options.step == "identify")
    return run_on_loop(parameters, design, options);

  nlohmann::json out;
  out["radial"] = cfg::radial_design_to_json(design);
  out["radial"]["resting_rotor"] = resting_rotor_json(design);
  const auto loop = rt::design::analyse_closed_loop(design);
  out["radial"]["full_loop"] = {{"poles", cfg::complex_vector_to_json(loop.poles)},
                                {"spectral_radius", loop.spectral_radius},
                                {"stable", loop.stable}};
  if (!options.frequencies_hz.empty()) {
    nlohmann::json points = nlohmann::json::array();
    std::vector<rt::design::FrequencyResponsePoint> responses;
    try {
      responses = rt::design::frequency_responses(design, options.frequencies_hz);
    } catch (const rt::design::DesignError& error) {
      throw OptionValueError(error.what());
    }
    auto complex_matrix = [](const Eigen::MatrixXcd& m) {
      return nlohmann::json{{"re", cfg::matrix_to_json(m.real())}, {"im", cfg::matrix_to_json(m.imag())}};
    };
    for (const auto& point : responses) {
      points.push_back({{"frequency_hz", point.frequency_hz},
                        {"plant", complex_matrix(point.plant_discrete)},
                        {"plant_continuous", complex_matrix(point.plant_continuous)},
                        {"controller", complex_matrix(point.controller)},
                        {"sensitivity", complex_matrix(point.sensitivity)}});
    }
    out["radial"]["frequency_responses"] = points;
    out["radial"]["peak_sensitivity"] = rt::design::peak_sensitivity(responses);
  }
  if (options.axial) out["axial"] = cfg::axial_pid_to_json(rt::design::design_axial_pid(parameters.axial));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  commission::Options options;
  try {
    options = commission::parse_command_line(argc, argv);
  } catch (const commission::UsageError& error) {
    std::cerr << "commission: " << error.what() << "\n" << commission::usage();
    return 2;
  }
  if (options.help) {
    std::cout << commission::usage();
    return 0;
  }
  try {
    std::cout << run(options).dump(2) << "\n";
    return 0;
  } catch (const OptionValueError& error) {
    std::cerr << "commission: bad option value: " << error.what() << "\n";
    return 2;
  } catch (const cfg::ConfigError& error) {
    std::cerr << "commission: configuration error: " << error.what() << "\n";
  } catch (const rt::design::DesignError& error) {
    std::cerr << "commission: design error (" << rt::design::to_string(error.code()) << "): " << error.what() << "\n";
  } catch (const cfg::RigSimConfigError& error) {
    std::cerr << "commission: twin configuration error: " << error.what() << "\n";
  } catch (const std::invalid_argument& error) {
    std::cerr << "commission: invalid input: " << error.what() << "\n";
  } catch (const std::runtime_error& error) {
    std::cerr << "commission: " << error.what() << "\n";
  }
  return 1;
}
