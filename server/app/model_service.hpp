#pragma once
/// @file
/// The current model (newest version of lineage "rig") and its seeding from config/machine.json.

#include <nlohmann/json.hpp>

#include "db/records.hpp"
#include "rt/model/machine_parameters.hpp"
#include "server/app/app_context.hpp"

namespace server::app {

inline constexpr const char* kModelLineage = "rig";

struct CurrentModel {
  db::ModelRecord record;
  rt::model::MachineParameters parameters;
};

/// Throws ApiError 503 when no model is stored.
CurrentModel current_model(const AppContext& ctx);
/// Stores config_dir/machine.json as version 1 when the store has no model (no-op otherwise).
void seed_model_from_config(AppContext& ctx);
/// The API view of a stored model, with matrices and poles computed from its parameters.
nlohmann::json model_json(const db::ModelRecord& record);

}  // namespace server::app
