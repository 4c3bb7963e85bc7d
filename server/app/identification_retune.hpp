#pragma once
/// @file
/// POST /api/retune: model update and redesign from a stored identification (off the I/O threads).
///
///  1. The run's radial FRF (G measured by the indirect closed-loop method) from the store.
///  2. Fit (rt/ident/parameter_fit): K_x, K_i per bearing, bending mode f, ζ and shape, current-loop
///     bandwidth, starting from the run's model with the mode estimate of the run.
///  3. A new model version in lineage "rig_identified" (parent: the run's model): machine parameters
///     with K_x, K_i = mean of the two bearings, ω_bw fitted; provenance "flexible_model" holds every
///     fitted parameter per bearing and "fit" the residuals. The current "rig" model is unchanged.
///  4. LQR with the flexible mode (rt/ident/retune) → a new gain set on that model (axial gains
///     copied from the gain set active during the identification), with predicted closed-loop and
///     observer poles, stability, predicted S_i peaks on the fitted model and on the measured G.
///  5. A run of kind "retune" with the answer as its metrics.
/// Errors (errors.hpp): NotFound unknown run; FieldError not an identification, too few FRF points,
/// no model; Rejected fit or design failed; Busy the identification is still running.

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "rt/ident/retune.hpp"

namespace server::app {

struct AppContext;

struct RetuneInput {
  std::int64_t identification_run_id = 0;
  rt::ident::RetuneRequest design;  ///< Bryson weights and observer noise of the redesign
  std::string name = "retune";      ///< of the new gain set
};

/// Does everything above and returns the answer, which is also the retune run's metrics.
nlohmann::json retune_from_identification(AppContext& ctx, const RetuneInput& input, const std::string& actor);

}  // namespace server::app
