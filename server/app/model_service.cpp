#include "server/app/model_service.hpp"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>

#include "config/loader/machine_config.hpp"
#include "db/store.hpp"
#include "server/app/errors.hpp"

namespace server::app {

using nlohmann::json;

namespace {

/// One seeding at a time (bc-server seeds at start; tests may call it concurrently).
std::mutex seed_mutex;

/// Collects {"source", "note"} of every leaf {"value": ...} into a flat dotted-key map.
void collect_provenance(const json& doc, const std::string& prefix, const std::string& fallback, json& out) {
  if (!doc.is_object()) return;
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    const auto& v = it.value();
    if (v.is_object() && v.contains("value")) {
      json p = {{"source", v.value("source", fallback)}};
      if (v.contains("note")) p["note"] = v["note"];
      out[key] = p;
    } else if (v.is_object()) {
      collect_provenance(v, key, fallback, out);
    } else if (v.is_number()) {
      out[key] = {{"source", fallback}};
    }
  }
}

}  // namespace

CurrentModel current_model(const AppContext& ctx) {
  auto record = ctx.store->latest_model(kModelLineage);
  if (!record)
    throw Unavailable("no model stored yet and " + ctx.config.config_dir + "/machine.json could not be loaded; PUT /api/model first");
  return {*record, cfg::parse_machine_parameters(record->parameters)};
}

void seed_model_from_config(AppContext& ctx) {
  std::lock_guard lock(seed_mutex);
  if (ctx.store->latest_model(kModelLineage)) return;
  const auto file = std::filesystem::path(ctx.config.config_dir) / "machine.json";
  std::ifstream in(file);
  if (!in) {
    std::cerr << "bc-server: " << file.string() << " not found; no model until PUT /api/model\n";
    return;
  }
  const json doc = json::parse(in);
  const auto params = cfg::parse_machine_parameters(doc);
  json provenance = json::object();
  collect_provenance(doc, "", "config/machine.json", provenance);
  auto record = ctx.store->create_model(kModelLineage, cfg::machine_parameters_to_json(params), provenance);
  ctx.log_event("model", "server", {{"action", "seeded"}, {"model_id", record.id}, {"from", file.string()}});
}

db::ModelRecord create_model_version(AppContext& ctx, const json& parameters, const std::string& actor) {
  const auto params = cfg::parse_machine_parameters(parameters);
  json provenance = json::object();
  collect_provenance(parameters, "", "operator:" + actor, provenance);
  auto latest = ctx.store->latest_model(kModelLineage);
  auto record = ctx.store->create_model(kModelLineage, cfg::machine_parameters_to_json(params), provenance,
                                        latest ? std::optional<std::int64_t>(latest->id) : std::nullopt);
  ctx.log_event("model", actor, {{"action", "new_version"}, {"model_id", record.id}, {"version", record.version}});
  return record;
}

}  // namespace server::app
