#pragma once
/// @file
/// The POST /api/identifications body → the request the domain runs (identification_plan.hpp).
///
/// `method` "multisine" (default) or "stepped_sine" chooses the plan; the fields both share (band,
/// points, extra frequencies, amplitudes, envelope, refine_mode) go to either, a field of the other
/// method is refused (422 naming it). Every field has the name of its plan member (both plans take the API's names); inputs
/// are the names of rt::excite::to_string ("x_D", "y_D", "x_ND", "y_ND", "z"). The multisine's inputs are the four
/// radial ones (given or not). Wrong type / unknown field → 400, out of range → 422, naming the API's
/// field (also for what the plan compilers refuse: rt::excite::PlanError names the member).

#include <nlohmann/json.hpp>

#include "rt/model/machine_parameters.hpp"
#include "server/app/identification_plan.hpp"

namespace server::api {

/// Parses and validates; limits come from the machine (T_s, backup clearance, drive current limit).
app::IdentificationRequest parse_identification_request(const nlohmann::json& body,
                                                        const rt::model::MachineParameters& machine);

}  // namespace server::api
