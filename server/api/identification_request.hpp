#pragma once
/// @file
/// The POST /api/identifications body → the request the domain runs (identification_plan.hpp).
///
/// Every field has the name of its rt::excite::SteppedSinePlan member; inputs are the names of
/// rt::excite::to_string ("x_D", "y_D", "x_ND", "y_ND", "z"). Wrong type / unknown field → 400, out
/// of range → 422, naming the field (also for what compile_plan refuses: rt::excite::PlanError).

#include <nlohmann/json.hpp>

#include "rt/model/machine_parameters.hpp"
#include "server/app/identification_plan.hpp"

namespace server::api {

/// Parses and validates; limits come from the machine (T_s, backup clearance, drive current limit).
app::IdentificationRequest parse_identification_request(const nlohmann::json& body,
                                                        const rt::model::MachineParameters& machine);

}  // namespace server::api
