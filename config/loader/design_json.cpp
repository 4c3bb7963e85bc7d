#include "config/loader/design_json.hpp"
#include "config/loader/json_text.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <set>

#include "rt/model/axial_model.hpp"
#include "rt/model/discretisation.hpp"

namespace cfg {
namespace {

std::complex<double> parse_complex(const nlohmann::json& value, const std::string& key) {
  if (value.is_number()) return {value.get<double>(), 0.0};
  if (value.is_object() && value.contains("re") && value.at("re").is_number() &&
      (!value.contains("im") || value.at("im").is_number())) {
    return {value.at("re").get<double>(), value.value("im", 0.0)};
  }
  throw ConfigError(key, key + " = " + shown(value) + ": must be a number or {\"re\": x, \"im\": y}");
}

std::vector<std::complex<double>> parse_poles(const nlohmann::json& value, const std::string& key) {
  if (!value.is_array()) throw ConfigError(key, key + " = " + shown(value) + ": must be an array of poles");
  std::vector<std::complex<double>> poles;
  for (std::size_t i = 0; i < value.size(); ++i) {
    poles.push_back(parse_complex(value.at(i), key + "[" + std::to_string(i) + "]"));
  }
  return poles;
}

rt::design::PlacementMethod parse_placement(const nlohmann::json& value, const std::string& key) {
  if (value == "automatic") return rt::design::PlacementMethod::automatic;
  if (value == "schur") return rt::design::PlacementMethod::schur;
  if (value == "robust") return rt::design::PlacementMethod::robust;
  throw ConfigError(key, key + " = " + shown(value) + ": must be \"automatic\", \"schur\" or \"robust\"");
}

double parse_number(const nlohmann::json& body, const char* key, double fallback) {
  if (!body.contains(key)) return fallback;
  const auto& value = body.at(key);
  if (!value.is_number() || !std::isfinite(value.get<double>())) {
    throw ConfigError(key, std::string(key) + " = " + shown(value) + ": must be a finite number");
  }
  return value.get<double>();
}

}  // namespace

nlohmann::json matrix_to_json(const Eigen::MatrixXd& matrix) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < matrix.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < matrix.cols(); ++j) row.push_back(matrix(i, j));
    rows.push_back(std::move(row));
  }
  return rows;
}

nlohmann::json complex_vector_to_json(const Eigen::VectorXcd& values) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < values.size(); ++i) out.push_back({{"re", values(i).real()}, {"im", values(i).imag()}});
  return out;
}

nlohmann::json model_to_json(const rt::model::MachineParameters& p, double speed_rad_s) {
  const auto model = rt::model::build_radial_model(p, speed_rad_s);
  const auto discrete = rt::model::discretise_zoh(model.continuous, p.sample_time_s);
  const auto augmented = rt::model::augment_with_integrators(discrete, p.bryson.integrator_gain_s);
  const auto axial = rt::model::build_axial_model(p.axial);
  const auto gravity = rt::model::gravity_holding_currents(p);
  nlohmann::json out;
  out["parameters"] = machine_parameters_to_json(p);
  out["state_order"] = {"i_x_D", "i_y_D", "i_x_ND", "i_y_ND", "x_D_b", "y_D_b", "x_ND_b", "y_ND_b",
                        "dx_D_b", "dy_D_b", "dx_ND_b", "dy_ND_b"};
  out["speed_rad_s"] = speed_rad_s;
  out["sample_time_s"] = p.sample_time_s;
  out["rotor"] = {{"M", matrix_to_json(model.rotor.mass_matrix)},
                  {"G", matrix_to_json(model.rotor.gyroscopic_matrix)},
                  {"T_b", matrix_to_json(model.rotor.bearing_transform)},
                  {"T_s", matrix_to_json(model.rotor.sensor_transform)},
                  {"M_b", matrix_to_json(model.rotor.bearing_mass_matrix)},
                  {"A_r", matrix_to_json(model.rotor.a)},
                  {"B_r", matrix_to_json(model.rotor.b)},
                  {"C_r", matrix_to_json(model.rotor.c)}};
  out["A"] = matrix_to_json(model.continuous.a);
  out["B"] = matrix_to_json(model.continuous.b);
  out["C"] = matrix_to_json(model.continuous.c);
  out["open_loop_poles_rad_s"] = complex_vector_to_json(model.continuous.a.eigenvalues());
  out["Phi"] = matrix_to_json(discrete.phi);
  out["Gamma"] = matrix_to_json(discrete.gamma);
  out["Phi_a"] = matrix_to_json(augmented.phi_a);
  out["Gamma_a"] = matrix_to_json(augmented.gamma_a);
  out["integrator_gain_s"] = augmented.integrator_gain_s;
  out["axial"] = {{"A", matrix_to_json(axial.a)},
                  {"B", matrix_to_json(axial.b)},
                  {"C", matrix_to_json(axial.c)},
                  {"open_loop_poles_rad_s", complex_vector_to_json(axial.a.eigenvalues())}};
  out["reference_numbers"] = {
      {"translation_pole_rad_s", std::sqrt(2.0 * p.position_stiffness_n_per_m / p.mass_kg)},
      {"tilt_pole_rad_s", std::sqrt(2.0 * p.position_stiffness_n_per_m * p.a_m * p.a_m / p.transverse_inertia_kgm2)},
      {"gravity_current_drive_end_a", gravity.drive_end_a},
      {"gravity_current_non_drive_end_a", gravity.non_drive_end_a},
      {"paper_initial_pole_z", std::exp(-std::sqrt(p.position_stiffness_n_per_m / p.mass_kg) * p.sample_time_s)}};
  return out;
}

nlohmann::json radial_design_to_json(const rt::design::RadialDesign& d) {
  using rt::design::to_string;
  const auto& r = d.request;
  nlohmann::json requested = nlohmann::json::array();
  for (const auto& z : r.requested_poles) requested.push_back({{"re", z.real()}, {"im", z.imag()}});
  nlohmann::json requested_observer = nlohmann::json::array();
  for (const auto& z : d.requested_observer_poles) requested_observer.push_back({{"re", z.real()}, {"im", z.imag()}});
  nlohmann::json out;
  out["method"] = to_string(r.method);
  out["inputs"] = {{"max_output_deviation_m", r.max_output_deviation_m},
                   {"max_input_a", r.max_input_a},
                   {"integral_weight", r.integral_weight},
                   {"integrator_gain_s", r.integrator_gain_s},
                   {"observer_method", to_string(r.observer_method)},
                   {"observer_process_noise_a", r.observer_process_noise_a},
                   {"observer_sensor_noise_m", r.observer_sensor_noise_m},
                   {"observer_factor", r.observer_factor},
                   {"speed_rad_s", r.speed_rad_s},
                   {"requested_poles", requested},
                   {"placement_method", to_string(r.placement_method)},
                   {"observer_placement_method", to_string(r.observer_placement_method)}};
  out["sample_time_s"] = d.sample_time_s;
  out["observer_form"] = "predictor: xhat(k+1) = Phi xhat(k) + Gamma u(k) + L (y(k) - C xhat(k))";
  out["integrator"] = "x_I(k+1) = x_I(k) + integrator_gain_s * (y(k) - r(k))";
  out["A"] = matrix_to_json(d.continuous.a);
  out["B"] = matrix_to_json(d.continuous.b);
  out["C"] = matrix_to_json(d.continuous.c);
  out["Phi"] = matrix_to_json(d.discrete.phi);
  out["Gamma"] = matrix_to_json(d.discrete.gamma);
  out["Phi_a"] = matrix_to_json(d.phi_a);
  out["Gamma_a"] = matrix_to_json(d.gamma_a);
  out["Q"] = d.q.size() ? matrix_to_json(d.q) : nlohmann::json(nullptr);
  out["R"] = d.r.size() ? matrix_to_json(d.r) : nlohmann::json(nullptr);
  out["K"] = matrix_to_json(d.k);
  out["K_I"] = matrix_to_json(d.k_i);
  out["L"] = matrix_to_json(d.l);
  out["closed_loop_poles"] = complex_vector_to_json(d.closed_loop_poles);
  out["observer_poles"] = complex_vector_to_json(d.observer_poles);
  out["requested_observer_poles"] = requested_observer;
  out["spectral_radius"] = d.spectral_radius;
  out["observer_spectral_radius"] = d.observer_spectral_radius;
  if (r.method == rt::design::DesignMethod::lqr) {
    out["P"] = matrix_to_json(d.p);
    out["dare"] = {{"solver", "SLICOT SB02OD"},
                   {"relative_residual", d.dare_relative_residual},
                   {"reciprocal_condition", d.dare_reciprocal_condition}};
  } else {
    out["placement"] = {{"method_used", to_string(d.placement_method_used)},
                        {"eigenvector_condition", d.controller_eigenvector_condition},
                        {"max_pole_error", d.controller_max_pole_error}};
  }
  if (d.observer_method == rt::design::ObserverMethod::kalman) {
    out["observer"] = {{"method", "kalman"},
                       {"solver", "SLICOT SB02OD on the dual (Phi^T, C^T, W = s_w^2 Gamma Gamma^T, V = s_y^2 I)"},
                       {"dare_relative_residual", d.observer_dare_relative_residual},
                       {"reciprocal_condition", d.observer_dare_reciprocal_condition}};
    out["observer_error_covariance"] = matrix_to_json(d.observer_error_covariance);
  } else {
    out["observer"] = {{"method", "pole_placement"},
                       {"method_used", to_string(d.observer_method_used)},
                       {"eigenvector_condition", d.observer_eigenvector_condition},
                       {"max_pole_error", d.observer_max_pole_error}};
  }
  return out;
}

nlohmann::json axial_pid_to_json(const rt::design::AxialPidDesign& d) {
  nlohmann::json poles = nlohmann::json::array();
  for (const auto& z : d.closed_loop_poles) poles.push_back({{"re", z.real()}, {"im", z.imag()}});
  return {{"bandwidth_rad_s", d.request.bandwidth_rad_s},
          {"derivative_filter_ratio", d.request.derivative_filter_ratio},
          {"k_p_a_per_m", d.k_p_a_per_m},
          {"k_i_a_per_m_s", d.k_i_a_per_m_s},
          {"k_d_a_s_per_m", d.k_d_a_s_per_m},
          {"derivative_filter_s", d.derivative_filter_s},
          {"open_loop_pole_rad_s", d.open_loop_pole_rad_s},
          {"closed_loop_poles_rad_s", poles}};
}

rt::design::RadialDesignRequest parse_radial_design_request(const nlohmann::json& body,
                                                            const rt::model::MachineParameters& parameters) {
  if (!body.is_object()) throw ConfigError("", "design request = " + shown(body) + ": must be an object");
  static const std::set<std::string> known = {"method", "max_output_deviation_m", "max_input_a", "integral_weight",
                                              "integrator_gain_s", "observer_factor", "speed_rad_s", "poles",
                                              "observer_poles", "placement_method", "observer_placement_method",
                                              "observer_method", "observer_process_noise_a", "observer_sensor_noise_m"};
  for (const auto& [key, value] : body.items()) {
    if (!known.count(key)) throw ConfigError(key, key + " = " + shown(value) + ": unknown key");
  }
  rt::design::DesignMethod method = rt::design::DesignMethod::lqr;
  if (body.contains("method")) {
    const auto& value = body.at("method");
    if (value == "lqr") {
      method = rt::design::DesignMethod::lqr;
    } else if (value == "pole_placement") {
      method = rt::design::DesignMethod::pole_placement;
    } else {
      throw ConfigError("method", "method = " + shown(value) + ": must be \"lqr\" or \"pole_placement\"");
    }
  }
  auto request = rt::design::default_request(parameters, method);
  request.max_output_deviation_m = parse_number(body, "max_output_deviation_m", request.max_output_deviation_m);
  request.max_input_a = parse_number(body, "max_input_a", request.max_input_a);
  request.integral_weight = parse_number(body, "integral_weight", request.integral_weight);
  request.integrator_gain_s = parse_number(body, "integrator_gain_s", request.integrator_gain_s);
  request.observer_factor = parse_number(body, "observer_factor", request.observer_factor);
  request.speed_rad_s = parse_number(body, "speed_rad_s", request.speed_rad_s);
  if (body.contains("poles")) {
    if (method != rt::design::DesignMethod::pole_placement) {
      throw ConfigError("poles", "poles: only used with method \"pole_placement\"");
    }
    request.requested_poles = parse_poles(body.at("poles"), "poles");
  }
  if (body.contains("observer_poles")) request.requested_observer_poles = parse_poles(body.at("observer_poles"), "observer_poles");
  if (body.contains("placement_method")) {
    request.placement_method = parse_placement(body.at("placement_method"), "placement_method");
  }
  if (body.contains("observer_placement_method")) {
    request.observer_placement_method = parse_placement(body.at("observer_placement_method"), "observer_placement_method");
  }
  request.observer_process_noise_a = parse_number(body, "observer_process_noise_a", request.observer_process_noise_a);
  request.observer_sensor_noise_m = parse_number(body, "observer_sensor_noise_m", request.observer_sensor_noise_m);
  // Without "observer_method", a pole-placement observer input (factor, poles, placement method)
  // means the paper's factor observer, as before the Kalman default; mixing the two is refused.
  static const char* const placement_keys[] = {"observer_factor", "observer_poles", "observer_placement_method"};
  static const char* const kalman_keys[] = {"observer_process_noise_a", "observer_sensor_noise_m"};
  const char* placement_key = nullptr;
  const char* kalman_key = nullptr;
  for (const char* key : placement_keys) if (!placement_key && body.contains(key)) placement_key = key;
  for (const char* key : kalman_keys) if (!kalman_key && body.contains(key)) kalman_key = key;
  if (body.contains("observer_method")) {
    const auto& value = body.at("observer_method");
    if (!value.is_string() || !rt::design::parse_observer_method(value.get<std::string>(), request.observer_method)) {
      throw ConfigError("observer_method",
                        "observer_method = " + shown(value) + ": must be \"kalman\" or \"pole_placement\"");
    }
  } else if (placement_key) {
    request.observer_method = rt::design::ObserverMethod::pole_placement;
  }
  const bool kalman = request.observer_method == rt::design::ObserverMethod::kalman;
  if (kalman && placement_key) {
    throw ConfigError(placement_key, std::string(placement_key) + ": only used with observer_method \"pole_placement\"");
  }
  if (!kalman && kalman_key) {
    throw ConfigError(kalman_key, std::string(kalman_key) + ": only used with observer_method \"kalman\"");
  }
  return request;
}

}  // namespace cfg
