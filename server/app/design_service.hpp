#pragma once
/// @file
/// Steps II–III in the server: a radial design (rt::design::design_radial, with the axial PID of the
/// same model) stored as a new gain set with its inputs, matrices (gainset_service.hpp's stored
/// form), predicted poles and verdict (stability of the complete loop, DARE residuals, placement
/// figures). A design rt refuses throws rt::design::DesignError naming the field; nothing is stored.

#include <string>

#include "db/records.hpp"
#include "rt/design/radial_design.hpp"
#include "server/app/app_context.hpp"
#include "server/app/model_service.hpp"

namespace server::app {

/// Designs on `model`, stores the gain set (named `name`; `method_name` is the stored method, "lqr"
/// or "pole_placement"), logs the event and returns the record.
db::GainSetRecord create_design(AppContext& ctx, const CurrentModel& model, rt::design::DesignMethod method,
                                const std::string& method_name, const rt::design::RadialDesignRequest& request,
                                const std::string& name, const std::string& actor);

}  // namespace server::app
