#pragma once
/// @file
/// JSON views of the model and of controller designs (CLI output, REST bodies), and the parser of a
/// design request. Matrices are row-major arrays of rows; complex numbers are {"re": x, "im": y}.
/// Errors name the offending key and value (cfg::ConfigError).

#include <nlohmann/json.hpp>

#include "config/loader/machine_config.hpp"
#include "rt/design/axial_pid.hpp"
#include "rt/design/radial_design.hpp"
#include "rt/model/radial_model.hpp"

namespace cfg {

nlohmann::json matrix_to_json(const Eigen::MatrixXd& matrix);
nlohmann::json complex_vector_to_json(const Eigen::VectorXcd& values);

/// Step I: M, T_b, T_s, M_b, A_r, B_r, C_r, the full (10) A, B, C, open-loop poles, Φ, Γ (ZOH at
/// T_s), Φ_a, Γ_a (12), the axial model (11) and the closed-form reference numbers.
nlohmann::json model_to_json(const rt::model::MachineParameters& parameters, double speed_rad_s = 0.0);

/// Steps II-III: inputs as used, A, B, C, Φ, Γ, Φ_a, Γ_a, Q, R, K, K_I, L, P, poles, conditioning.
nlohmann::json radial_design_to_json(const rt::design::RadialDesign& design);

nlohmann::json axial_pid_to_json(const rt::design::AxialPidDesign& design);

/// {"method": "lqr"|"pole_placement", "max_output_deviation_m", "max_input_a", "integral_weight",
///  "integrator_gain_s", "observer_factor", "speed_rad_s", "poles": [number | {"re","im"}],
///  "observer_poles": [...], "placement_method": "automatic"|"schur"|"robust",
///  "observer_placement_method": ..., "observer_method": "kalman"|"pole_placement",
///  "observer_process_noise_a", "observer_sensor_noise_m"}; every key optional, defaults from the
///  machine's Bryson block and RadialDesignRequest. Without "observer_method" the observer is the
///  Kalman predictor unless a pole-placement observer key (observer_factor, observer_poles,
///  observer_placement_method) is present; a key of the other observer method is a ConfigError.
rt::design::RadialDesignRequest parse_radial_design_request(const nlohmann::json& body,
                                                            const rt::model::MachineParameters& parameters);

}  // namespace cfg
