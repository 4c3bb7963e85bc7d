#pragma once
/// @file
/// Step I in the server: the current model (newest version of lineage "rig"), its seeding from
/// config/machine.json, and new versions from operator-given parameters.

#include <string>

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

/// Throws Unavailable when no model is stored.
CurrentModel current_model(const AppContext& ctx);
/// Stores config_dir/machine.json as version 1 when the store has no model (no-op otherwise).
void seed_model_from_config(AppContext& ctx);
/// A new version of lineage "rig" from a machine.json-shaped document (bare numbers allowed):
/// every field validated first (cfg::ConfigError names the dotted key and value), the provenance
/// of a value without its own "source" is "operator:<actor>". Logged as a model event.
db::ModelRecord create_model_version(AppContext& ctx, const nlohmann::json& parameters, const std::string& actor);

}  // namespace server::app
