#pragma once
/// @file
/// POST /api/identifications body → stepped-sine plan (rt/excite), every field checked and named.
///
/// API names (docs/api.md) map onto rt::excite::SteppedSinePlan: f_min_hz → start_hz,
/// f_max_hz → stop_hz, inputs ["x_D","y_D","x_ND","y_ND","z"] → ExcitationInput; the rest keep their
/// names. Wrong type / unknown field → ApiError 400, out of range → 422 naming the field.

#include <string>

#include <nlohmann/json.hpp>

#include "rt/excite/stepped_sine.hpp"
#include "rt/model/machine_parameters.hpp"

namespace server::app {

struct IdentificationRequest {
  rt::excite::SteppedSinePlan plan;
  rt::excite::SteppedSineSchedule schedule;  ///< compiled for the machine's T_s
  bool refine_mode = false;                  ///< second pass around the first mode found
};

/// Parses and validates; limits come from the machine (T_s, backup clearance, drive current limit).
IdentificationRequest parse_identification_request(const nlohmann::json& body,
                                                   const rt::model::MachineParameters& machine);

/// "x_D" … "z" (API names of the excitation inputs / outputs).
const char* api_input_name(rt::excite::ExcitationInput input);

/// The plan's inputs and settings as JSON (stored in the run's config snapshot).
nlohmann::json plan_json(const rt::excite::SteppedSinePlan& plan, bool refine_mode);

}  // namespace server::app
