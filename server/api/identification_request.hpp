#pragma once
/// @file
/// The POST /api/identifications body → the request the domain runs (identification_plan.hpp).
///
/// Request names map onto rt::excite::SteppedSinePlan: f_min_hz → start_hz, f_max_hz → stop_hz,
/// inputs ["x_D","y_D","x_ND","y_ND","z"] → ExcitationInput (app::input_from_name); the rest keep
/// their names. Wrong type / unknown field → 400, out of range → 422, naming the API's field (also
/// for what compile_plan refuses: rt::excite::PlanError names the plan's member).

#include <nlohmann/json.hpp>

#include "rt/model/machine_parameters.hpp"
#include "server/app/identification_plan.hpp"

namespace server::api {

/// Parses and validates; limits come from the machine (T_s, backup clearance, drive current limit).
app::IdentificationRequest parse_identification_request(const nlohmann::json& body,
                                                        const rt::model::MachineParameters& machine);

}  // namespace server::api
