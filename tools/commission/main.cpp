// commission: steps I-III of the paper from the command line, JSON on stdout.
#include <iostream>

#include "config/loader/design_json.hpp"
#include "config/loader/machine_config.hpp"
#include "rt/design/analysis.hpp"
#include "rt/design/axial_pid.hpp"
#include "rt/design/design_error.hpp"
#include "tools/commission/command_line.hpp"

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

nlohmann::json run(const commission::Options& options) {
  const auto parameters = cfg::load_machine_parameters(options.config_dir);
  if (options.step == "model") return cfg::model_to_json(parameters, options.speed_rad_s.value_or(0.0));

  nlohmann::json body = {{"method", options.method}};
  if (options.max_output_deviation_m) body["max_output_deviation_m"] = *options.max_output_deviation_m;
  if (options.max_input_a) body["max_input_a"] = *options.max_input_a;
  if (options.integral_weight) body["integral_weight"] = *options.integral_weight;
  if (options.integrator_gain_s) body["integrator_gain_s"] = *options.integrator_gain_s;
  if (options.observer_factor) body["observer_factor"] = *options.observer_factor;
  if (options.speed_rad_s) body["speed_rad_s"] = *options.speed_rad_s;
  if (options.placement_method) body["placement_method"] = *options.placement_method;
  if (!options.poles.empty()) body["poles"] = poles_json(options.poles);
  if (!options.observer_poles.empty()) body["observer_poles"] = poles_json(options.observer_poles);
  rt::design::RadialDesignRequest request;
  try {
    request = cfg::parse_radial_design_request(body, parameters);
  } catch (const cfg::ConfigError& error) {
    throw OptionValueError(error.what());
  }
  rt::design::RadialDesign design;
  try {
    design = rt::design::design_radial(parameters, request);
  } catch (const rt::design::DesignError& error) {
    const bool bad_value = error.code() == rt::design::DesignErrorCode::invalid_input ||
                           error.code() == rt::design::DesignErrorCode::non_finite;
    if (bad_value) throw OptionValueError(error.what());
    throw;
  }

  nlohmann::json out;
  out["radial"] = cfg::radial_design_to_json(design);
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
  } catch (const std::invalid_argument& error) {
    std::cerr << "commission: invalid input: " << error.what() << "\n";
  }
  return 1;
}
