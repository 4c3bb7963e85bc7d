#pragma once
/// @file
/// The limits a lift-up (step IV simulation, step V rig run) is judged against, each with where its
/// value comes from, and the per-metric verdict the API reports as `metrics.requirements`.
///
/// Limits (SI units), per end D and ND:
///   overshoot_m           ≤ max_overshoot_m           (rt::loop::LiftupRequirements default, 100 µm)
///   settling_time_s       ≤ max_settling_time_s       (default 0.3 s; band settle_band_m = 10 µm)
///   peak_current_a        ≤ 1.01 · drive_current_limit_a of the run's model (config/machine.json;
///                                                      1 % allowance for measurement noise)
///   steady_rms_current_a  ≤ max_steady_rms_current_a  (default 3 A; gravity needs m·g/(2·K_i))
///   final_error_m         ≤ max_final_error_m         (default 5 µm)
/// The comparisons are those of rt::loop::compute_liftup_metrics; requirements_json recomputes each
/// metric's verdict from the same limits so the UI can show limit and pass per row.

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "rt/loop/liftup.hpp"
#include "rt/model/machine_parameters.hpp"

namespace server::app {

/// Requirements plus the human-readable source of each limit.
struct SourcedRequirements {
  rt::loop::LiftupRequirements limits;
  std::string peak_current_source;  ///< e.g. "config/machine.json drive_current_limit_a (model 3)"
};

/// The drive limit comes from the model the run uses (its parameters were seeded from
/// config/machine.json or replaced by PUT /api/model); the other limits are the documented
/// rt::loop defaults. `model_id` only labels the source.
SourcedRequirements liftup_requirements_for(const rt::model::MachineParameters& machine,
                                            std::optional<std::int64_t> model_id);

/// {"<metric>": {"limit", "unit", "comparison": "<=", "source", "ends": [{"end": "D", "value",
/// "pass"}, ...], "pass"}, ..., "levitation": {...}, "no_trip": {...}} for a computed result.
nlohmann::json requirements_json(const SourcedRequirements& requirements,
                                 const rt::loop::LiftupResult& result);

}  // namespace server::app
