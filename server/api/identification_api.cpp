// Step VI: POST /api/identifications, progress, abort; GET /api/runs/{id}/frf (JSON, CSV, .mat).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

#include "db/store.hpp"
#include "rt/ident/export/mat_export.hpp"
#include "server/api/identification_json.hpp"
#include "server/api/identification_request.hpp"
#include "server/api/routes.hpp"
#include "server/app/app_context.hpp"
#include "server/app/identification_results.hpp"
#include "server/app/identification_service.hpp"
#include "server/app/rig_service.hpp"
#include "server/http/json_body.hpp"
#include "server/http/problem.hpp"

namespace server::api {

namespace {

IdentificationService& identification(AppContext& ctx) {
  return running_rig(ctx).identification();
}

/// The stored evaluation rows of an identification run that has ended (409 while none exist).
std::vector<db::FrfPoint> finished_rows(const AppContext& ctx, std::int64_t run_id) {
  const json doc = stored_frf_json(ctx, run_id);  // 404 unless an identification run
  if (doc["frf"].is_null())
    throw ApiError(409, "run " + std::to_string(run_id) + " has no FRF estimate yet (status " + doc["status"].get<std::string>() +
                            "); the estimate is stored when the run ends", "format");
  return ctx.store->list_frf_points(run_id);
}

ApiResponse mat_export(const AppContext& ctx, std::int64_t run_id) {
  std::vector<rt::ident::FrfPoint> frf;
  std::vector<rt::ident::Matrix4cd> model;
  frf_points_from_rows(finished_rows(ctx, run_id), frf, model);
  if (frf.empty()) throw ApiError(409, "run " + std::to_string(run_id) + " has no radial FRF (only axial)", "format");
  // libmatio writes files: a private temporary file, read back and removed.
  std::random_device rd;
  const auto path = std::filesystem::temp_directory_path() /
                    ("bc-frf-" + std::to_string(run_id) + "-" + std::to_string(rd()) + ".mat");
  std::string bytes;
  try {
    rt::ident::write_frf_mat(path.string(), frf, model);
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(path, ec);
    throw;
  }
  std::error_code ec;
  std::filesystem::remove(path, ec);
  ApiResponse res;
  res.status = 200;
  res.content_type = "application/x-matlab-data";
  res.body = std::move(bytes);
  res.headers.emplace_back("Content-Disposition", "attachment; filename=\"frf-run-" + std::to_string(run_id) + ".mat\"");
  return res;
}

/// Live points while the job runs, the stored evaluation after.
json frf_json(const AppContext& ctx, std::int64_t run_id) {
  if (ctx.rig)
    if (const auto job = ctx.rig->identification().job_of(run_id); job && job->running()) return live_frf_json(*job);
  return stored_frf_json(ctx, run_id);
}

/// Live progress of the rig's current or last job, else the stored run's.
json progress_of(const AppContext& ctx, std::int64_t run_id) {
  if (!ctx.rig) {
    json j = stored_frf_json(ctx, run_id)["progress"];
    return j.is_null() ? json{{"run_id", run_id}} : j;
  }
  if (const auto job = ctx.rig->identification().job_of(run_id)) return progress_json(job->progress());
  return stored_progress_json(ctx, run_id);
}

ApiResponse get_frf(AppContext& ctx, ApiRequest& r) {
  for (const auto& [key, value] : r.query)
    if (key != "format") throw ApiError(400, "unknown query parameter '" + key + "' (allowed: format)", key);
  const auto id = http::parse_path_id(r, "id");
  const auto format = r.query_param("format").value_or("json");
  if (format == "json") {
    return ApiResponse::json(200, frf_json(ctx, id).dump());
  }
  if (format == "csv") {
    ApiResponse res;
    res.status = 200;
    res.content_type = "text/csv; charset=utf-8";
    res.body = frf_csv(finished_rows(ctx, id));
    res.headers.emplace_back("Content-Disposition", "attachment; filename=\"frf-run-" + std::to_string(id) + ".csv\"");
    return res;
  }
  if (format == "mat") return mat_export(ctx, id);
  throw ApiError(422, "query parameter 'format' must be json, csv or mat (got '" + format + "')", "format");
}

}  // namespace

void register_identification_routes(http::Router& router, AppContext& ctx) {
  router.add({"POST", "/api/identifications", http::Access::operator_control, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                const json body = http::parse_json_object_body(r);
                auto& service = identification(ctx);  // 503 before the body is judged, as without a rig
                auto request = parse_identification_request(body, service.machine());
                return ApiResponse::json(202, start_json(service.start(std::move(request), r.principal->name)).dump());
              },
              {"Step VI: identification on the levitating rotor, method multisine (default: orthogonal multisines on "
               "the four radial inputs at once) or stepped_sine (one input and frequency at a time; also the axial "
               "input) (runs on its own thread; progress over GET /api/identifications/{run_id} and "
               "ident_progress/ident_point stream messages). Stores a run of kind identification. 409 unless "
               "levitating or while another runs.",
               R"({"method":"multisine","f_min_hz":1,"f_max_hz":750,"points":36,"current_limit_a":8,"displacement_limit_m":6e-5})", {}, {409, 422, 503}}});

  router.add({"GET", "/api/identifications/{run_id}", http::Access::viewer, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                const auto id = http::parse_path_id(r, "run_id");
                return ApiResponse::json(200, progress_of(ctx, id).dump());
              },
              {"Progress of an identification: status, phase, fraction, elapsed_s, time_left_s (wall), records.", "", {}, {404}}});

  router.add({"POST", "/api/identifications/{run_id}/abort", http::Access::operator_control, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                http::reject_unknown_fields(http::parse_json_object_body(r), {});
                const auto id = http::parse_path_id(r, "run_id");
                identification(ctx).abort(id, r.principal->name);
                return ApiResponse::json(202, json{{"run_id", id}, {"status", "aborting"}}.dump());
              },
              {"Clean abort: the excitation ramps to zero, the rotor stays levitating, finished points are kept and evaluated.",
               "{}", {}, {404, 409, 503}}});

  router.add({"GET", "/api/runs/{id}/frf", http::Access::viewer, http::Execution::read,
              [&ctx](ApiRequest& r) { return get_frf(ctx, r); },
              {"FRF of an identification run: live points while running; after it ends the indirect closed-loop G, S_i, "
               "coherence, model overlay, first mode, ISO 14839-3/-2. format=csv|mat exports the radial estimate.",
               "", {"format"}, {404, 409, 422}}});
}

}  // namespace server::api
