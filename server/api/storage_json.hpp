#pragma once
/// @file
/// JSON of the storage budget and its use (GET /api/storage; the budget part of /api/health).

#include <nlohmann/json.hpp>

#include "server/app/app_context.hpp"

namespace server::api {

/// db::Store::storage_status() with `budget_source` ("server.json" or "default", see
/// docs/storage.md) and the times as ISO text.
nlohmann::json storage_status_json(const app::AppContext& ctx);

}  // namespace server::api
