// Storage budget and retention: GET /api/storage; pin and unpin a run's samples.
#include "db/errors.hpp"
#include "db/store.hpp"
#include "server/api/routes.hpp"
#include "server/api/storage_json.hpp"
#include "server/app/app_context.hpp"
#include "server/http/json_body.hpp"

namespace server::api {

json storage_status_json(const AppContext& ctx) {
  const db::StorageStatus s = ctx.store->storage_status();
  auto opt = [](const std::optional<std::int64_t>& v) { return v ? json(*v) : json(nullptr); };
  return {{"budget_bytes", opt(s.budget_bytes)},
          {"budget_source", ctx.config.storage.budget_bytes ? "server.json" : s.budget_bytes ? "default" : "unlimited"},
          {"free_floor_bytes", s.free_floor_bytes},
          {"used_bytes", s.used_bytes},
          {"pinned_bytes", s.pinned_bytes},
          {"pinned_runs", s.pinned_runs},
          {"summary_bytes", s.summary_bytes},
          {"evicted_runs", s.evicted_runs},
          {"evicted_bytes", s.evicted_bytes},
          {"file_bytes", s.file_bytes},
          {"disk_free_bytes", opt(s.disk_free_bytes)},
          {"last_recording_stopped", s.last_recording_stopped}};
}

namespace {

/// Pins (pin = true) or unpins run {id}; a run that keeps nothing to pin is a 409 naming it.
ApiResponse set_pin(AppContext& ctx, ApiRequest& r, bool pin) {
  http::reject_unknown_query(r, {});
  if (pin) http::reject_unknown_fields(http::parse_json_object_body(r), {});
  const auto id = http::parse_path_id(r, "id");
  db::RunRecord run;
  try {
    run = pin ? ctx.store->pin_run(id, r.principal->name) : ctx.store->unpin_run(id, r.principal->name);
  } catch (const db::Conflict& e) {
    throw ApiError(409, e.what(), "id");
  }
  return ApiResponse::json(200, run_json(run).dump());
}

}  // namespace

void register_storage_routes(http::Router& router, AppContext& ctx) {
  router.add({"GET", "/api/storage", http::Access::viewer, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                http::reject_unknown_query(r, {});
                return ApiResponse::json(200, storage_status_json(ctx).dump());
              },
              {"Storage budget and use: the budget for full-rate samples (and where it came from), the free-space "
               "floor, bytes used, pinned, evicted, the permanent summaries, the database file, free disk, the last "
               "recording that stopped for lack of room.", "", {}, {}}});

  router.add({"POST", "/api/runs/{id}/pin", http::Access::operator_role, http::Execution::io_thread,
              [&ctx](ApiRequest& r) { return set_pin(ctx, r, true); },
              {"Pin a run: its samples are never evicted (they still count toward the budget). Idempotent; 409 if "
               "the run keeps no samples to pin (evicted, deleted, recorded with none).", "{}", {}, {404, 409}}});

  router.add({"DELETE", "/api/runs/{id}/pin", http::Access::operator_role, http::Execution::io_thread,
              [&ctx](ApiRequest& r) { return set_pin(ctx, r, false); },
              {"Unpin a run: once ended, its samples are evictable again (oldest first). Idempotent.", "", {},
               {404}}});
}

}  // namespace server::api
