#pragma once
/// @file
/// Gain sets as stored (db::GainSetRecord.matrices) ⇄ runtime gain sets, and the stability check
/// of a stored gain set on another (the current) model.
///
/// The check builds the complete discrete loop of the plant (Φ, Γ, C of the current model) with the
/// gain set's predictor estimator (its own Φ_g, Γ_g, C_g) and integrators, state [x; x̂; x_I]:
///   x(k+1)   = Φ x − Γ K x̂ − Γ K_I x_I
///   x̂(k+1)  = L C x + (Φ_g − Γ_g K − L C_g) x̂ − Γ_g K_I x_I
///   x_I(k+1) = g C x + x_I
/// and requires its spectral radius below 1.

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

nlohmann::json gain_set_json(const db::GainSetRecord& record, bool with_matrices);

}  // namespace server::app
