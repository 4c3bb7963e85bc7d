#pragma once
/// @file
/// JSON of a stored run (GET /api/runs/{id} and every answer that returns a run).

#include <nlohmann/json.hpp>

#include "db/records.hpp"

namespace server::api {

nlohmann::json run_json(const db::RunRecord& r);

}  // namespace server::api
