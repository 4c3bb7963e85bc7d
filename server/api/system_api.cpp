// GET /api/health, /api/whoami, control lease, event log, jobs.
#include <cstdio>
#include <ctime>
#include <iostream>

#include "db/errors.hpp"
#include "db/store.hpp"
#include "server/api/routes.hpp"
#include "server/api/storage_json.hpp"
#include "server/app/app_context.hpp"
#include "server/app/rig_service.hpp"
#include "server/auth/authenticator.hpp"
#include "server/http/json_body.hpp"
#include "server/http/problem.hpp"
#include "server/jobs/job_pool.hpp"
#include "server/stream/stream_hub.hpp"

namespace server::api {

namespace {

json control_json(const auth::ControlStatus& s) {
  return {{"holder", s.holder ? json(*s.holder) : json(nullptr)},
          {"lease_expires_in_s", s.holder ? s.lease_expires_in_s : 0.0}};
}

json job_json(const jobs::JobInfo& j) {
  json out = {{"id", j.id},         {"kind", j.kind},         {"actor", j.actor},
              {"status", jobs::to_string(j.status)}, {"progress", j.progress}, {"created", iso_time(j.created_ns)}};
  if (!j.detail.empty()) out["detail"] = j.detail;
  if (j.finished_ns) out["finished"] = iso_time(j.finished_ns);
  return out;
}

json event_json(const db::EventRecord& e) {
  json out = {{"id", e.id},       {"time", iso_time(e.t_ns)}, {"t_ns", e.t_ns},
              {"kind", e.kind},   {"actor", e.actor},         {"details", e.details}};
  out["run_id"] = e.run_id ? json(*e.run_id) : json(nullptr);
  return out;
}

}  // namespace

void register_system_routes(http::Router& router, AppContext& ctx) {
  router.add({"GET", "/api/health", http::Access::public_, http::Execution::io_thread,
              [&ctx](ApiRequest&) {
                const double uptime = std::chrono::duration<double>(std::chrono::steady_clock::now() - ctx.started).count();
                // Background writes (recorded samples, events) fail without a caller to tell: a
                // failure in the last minute (disk full, I/O error) makes the server "degraded".
                const auto w = ctx.store->writer_stats();
                const std::int64_t now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                std::chrono::system_clock::now().time_since_epoch()).count();
                const bool recent = w.async_failures > 0 && now_ns - w.last_async_error_ns < 60'000'000'000LL;
                json storage = {{"write_failures", w.async_failures},
                                {"queue_depth", w.queue_depth},
                                {"last_error", w.async_failures ? json(w.last_async_error) : json(nullptr)},
                                {"last_error_time", w.async_failures ? json(iso_time(w.last_async_error_ns)) : json(nullptr)}};
                // The budget and its use; a recording that could not fit even after eviction in the
                // last minute makes the server "degraded" too (the rotor stays up; docs/storage.md).
                bool stopped_recently = false;
                try {
                  const json budget = storage_status_json(ctx);
                  for (const char* k : {"budget_bytes", "used_bytes", "free_floor_bytes", "disk_free_bytes"}) storage[k] = budget[k];
                  const json& stopped = budget["last_recording_stopped"];
                  storage["recording_stopped"] = stopped;
                  stopped_recently = stopped.is_object() && now_ns - stopped.value("time_ns", std::int64_t{0}) < 60'000'000'000LL;
                } catch (const std::exception& e) {
                  storage["status_error"] = e.what();  // liveness answers even when the store cannot
                }
                json body = {{"status", recent || stopped_recently ? "degraded" : "ok"},
                             {"version", kSoftwareVersion},
                             {"rig", ctx.config.rig},
                             {"rig_running", ctx.rig != nullptr},
                             {"uptime_s", uptime},
                             {"storage", storage}};
                return ApiResponse::json(200, body.dump());
              },
              {"Liveness: version, rig selector, uptime, storage write failures, budget and use (status degraded after a "
               "failed write or a recording stopped for lack of room in the last "
               "minute). No token needed.", "", {}, {}}});

  router.add({"GET", "/api/whoami", http::Access::viewer, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                json body = {{"name", r.principal->name},
                             {"role", r.principal->role},
                             {"holds_control", ctx.auth->holds_control(r.principal->name)}};
                return ApiResponse::json(200, body.dump());
              },
              {"The caller's token name and role, and whether it holds control.", "", {}, {}}});

  router.add({"GET", "/api/control", http::Access::viewer, http::Execution::io_thread,
              [&ctx](ApiRequest&) { return ApiResponse::json(200, control_json(ctx.auth->control_status()).dump()); },
              {"Who holds control (one operator at a time) and when the lease expires.", "", {}, {}}});

  router.add({"POST", "/api/control/take", http::Access::operator_role, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                http::reject_unknown_fields(http::parse_json_object_body(r), {});
                const bool had = ctx.auth->holds_control(r.principal->name);
                auto s = ctx.auth->take_control(r.principal->name);
                if (!had) ctx.log_event("auth", r.principal->name, {{"action", "take_control"}});
                return ApiResponse::json(200, control_json(s).dump());
              },
              {"Take (or renew) the control lease. 409 while another operator holds it.", "{}", {}, {409}}});

  router.add({"POST", "/api/control/release", http::Access::operator_role, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                http::reject_unknown_fields(http::parse_json_object_body(r), {});
                const bool had = ctx.auth->holds_control(r.principal->name);
                auto s = ctx.auth->release_control(r.principal->name);
                if (had) ctx.log_event("auth", r.principal->name, {{"action", "release_control"}});
                return ApiResponse::json(200, control_json(s).dump());
              },
              {"Release the control lease. 409 if another operator holds it.", "{}", {}, {409}}});

  router.add({"GET", "/api/events", http::Access::viewer, http::Execution::read,
              [&ctx](ApiRequest& r) {
                http::reject_unknown_query(r, {"kind", "run_id", "page_size", "page_token"});
                db::EventQuery q;
                if (auto k = r.query_param("kind")) {
                  bool known = false;
                  for (const char* kind : db::kEventKinds) known = known || *k == kind;
                  if (!known) throw ApiError(422, "query parameter 'kind' = '" + *k + "' is not an event kind", "kind");
                  q.kind = *k;
                }
                if (auto rid = r.query_param("run_id")) q.run_id = http::parse_query_int("run_id", *rid, 1, INT64_MAX);
                if (auto ps = r.query_param("page_size")) q.page_size = static_cast<int>(http::parse_query_int("page_size", *ps, 1, db::kMaxPageSize));
                if (auto pt = r.query_param("page_token")) q.page_token = *pt;
                db::EventPage page;
                try {
                  page = ctx.store->list_events(q);
                } catch (const db::InvalidArgument& e) {
                  throw ApiError(400, e.what(), "page_token");
                }
                json events = json::array();
                for (const auto& e : page.events) events.push_back(event_json(e));
                return ApiResponse::json(200, json{{"events", events}, {"next_page_token", page.next_page_token}}.dump());
              },
              {"Event log, newest first, cursor pagination.", "", {"kind", "run_id", "page_size", "page_token"}, {400, 422}}});

  router.add({"GET", "/api/jobs", http::Access::viewer, http::Execution::io_thread,
              [&ctx](ApiRequest&) {
                json list = json::array();
                if (ctx.jobs)
                  for (const auto& j : ctx.jobs->list()) list.push_back(job_json(j));
                return ApiResponse::json(200, json{{"jobs", list}}.dump());
              },
              {"Jobs (design, simulation, export) with status and progress, newest first.", "", {}, {}}});

  router.add({"GET", "/api/jobs/{id}", http::Access::viewer, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                const auto id = http::parse_path_id(r, "id");
                auto j = ctx.jobs ? ctx.jobs->get(static_cast<std::uint64_t>(id)) : std::nullopt;
                if (!j) throw ApiError(404, "no job with id " + std::to_string(id), "id");
                return ApiResponse::json(200, job_json(*j).dump());
              },
              {"One job.", "", {}, {404}}});

  // Cancelling changes nothing but the job it stops, so like a trip it needs the operator role,
  // not control: whoever watches a design or simulation hog the worker may stop it.
  router.add({"DELETE", "/api/jobs/{id}", http::Access::operator_role, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                http::reject_unknown_query(r, {});
                const auto id = http::parse_path_id(r, "id");
                auto j = ctx.jobs ? ctx.jobs->cancel(static_cast<std::uint64_t>(id), r.principal->name) : std::nullopt;
                if (!j) throw ApiError(404, "no job with id " + std::to_string(id), "id");
                ctx.log_event("job", r.principal->name, {{"action", "cancel"}, {"job_id", id}, {"status", jobs::to_string(j->status)}});
                return ApiResponse::json(200, job_json(*j).dump());
              },
              {"Cancel a job: a queued one never runs, a running one stops at its next step; its request is "
               "answered 409 naming who cancelled it, and nothing is stored. A finished job is left as it is.",
               "", {}, {404}}});
}

}  // namespace server::api
