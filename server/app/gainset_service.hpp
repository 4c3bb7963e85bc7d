#pragma once
/// @file
/// Gain sets as stored (db::GainSetRecord.matrices) ⇄ runtime gain sets, and the stability check
/// of a stored gain set on another (the current) model: the complete discrete loop of the current
/// model's plant under the gain set's own estimator (rt::design::closed_loop_matrix, the one
/// definition) must have a spectral radius below 1.
///
/// Stored form: "Phi", "Gamma", "C", "K", "K_I", "L" (arrays of rows), "sample_time_s",
/// "integrator_gain_s", and "axial" {k_p_a_per_m, k_i_a_per_m_s, k_d_a_s_per_m, derivative_filter_s}.

#include <nlohmann/json.hpp>

#include "db/records.hpp"
#include "rt/control/gain_set.hpp"
#include "rt/model/machine_parameters.hpp"

namespace server::app {

struct StabilityVerdict {
  bool stable = false;
  double spectral_radius = 0.0;
};

StabilityVerdict check_gain_set_on_model(const db::GainSetRecord& gain_set,
                                         const rt::model::MachineParameters& plant);

/// Throws Rejected if the stored matrices do not form a runtime gain set.
rt::control::RadialGainSet radial_gain_set_from_record(const db::GainSetRecord& gain_set);
rt::control::AxialPidGains axial_gains_from_record(const db::GainSetRecord& gain_set);
/// The stored form of a runtime gain set (the inverse of radial_gain_set_from_record), and of the
/// axial PID gains ("axial").
nlohmann::json stored_gain_set_matrices(const rt::control::RadialGainSet& gains);
nlohmann::json stored_axial_gains(const rt::control::AxialPidGains& axial);

nlohmann::json gain_set_json(const db::GainSetRecord& record, bool with_matrices);

}  // namespace server::app
