#include "server/api/identification_json.hpp"

#include "db/store.hpp"
#include "server/app/app_context.hpp"
#include "server/app/identification_results.hpp"
#include "server/stream/stream_hub.hpp"

namespace server::api {

using nlohmann::json;
using rt::excite::ExcitationInput;

namespace {

json input_names(const std::vector<ExcitationInput>& inputs) {
  json out = json::array();
  for (auto in : inputs) out.push_back(rt::excite::to_string(in));
  return out;
}

/// The four radial outputs, named as the radial inputs.
json radial_outputs() {
  return input_names({ExcitationInput::x_d, ExcitationInput::y_d, ExcitationInput::x_nd, ExcitationInput::y_nd});
}

}  // namespace

json progress_json(const app::JobProgress& p) {
  const bool done = p.finished();
  const double planned = p.elapsed_s + p.time_left_s;
  json current = nullptr;
  if (p.current && p.current->block >= 0)
    current = {{"block", p.current->block}, {"blocks", p.current->blocks}};   // the multisine: every input and line
  else if (p.current)
    current = {{"input", rt::excite::to_string(p.current->input)}, {"frequency_hz", p.current->frequency_hz}};
  return {{"run_id", p.run_id},
          {"status", app::to_string(p.status)},
          {"phase", app::to_string(p.phase)},
          {"fraction", done ? 1.0 : (planned > 0 ? p.elapsed_s / planned : 0.0)},
          {"elapsed_s", p.elapsed_s},
          {"time_left_s", p.time_left_s},
          {"planned_s", planned},
          {"rig_elapsed_s", p.rig_elapsed_s},
          {"rig_time_left_s", p.rig_time_left_s},
          {"planned_rig_s", p.rig_elapsed_s + p.rig_time_left_s},
          {"records_published", p.records_published},
          {"records_planned", p.records_planned},
          {"current", current},
          {"abort_reason", app::to_string(p.abort_reason)},
          {"detail", p.detail}};
}

json start_json(const app::IdentificationStart& start) {
  json out = progress_json(start.progress);
  out["method"] = rt::ident::to_string(start.method);
  out["frequencies_hz"] = start.frequencies_hz;
  out["inputs"] = input_names(start.inputs);
  out["parent_run_id"] = start.parent_run_id ? json(*start.parent_run_id) : json(nullptr);
  out["nominal_s"] = start.nominal_s;
  return out;
}

json live_frf_json(const app::IdentificationJob& job) {
  json points = json::array();
  const auto records = job.points();
  for (std::size_t i = 0; i < records.size(); ++i) points.push_back(app::point_json(records[i], i));
  return {{"run_id", job.run_id()}, {"status", "running"}, {"partial", true},
          {"method", rt::ident::to_string(job.request().method)},
          {"inputs", input_names(app::sweep_pass(job.request()).inputs())}, {"outputs", radial_outputs()},
          {"points", points}, {"frf", nullptr}, {"mode", nullptr}, {"iso14839_3", nullptr},
          {"iso14839_2", nullptr}, {"progress", progress_json(job.progress())}};
}

json stored_frf_json(const app::AppContext& ctx, std::int64_t run_id) {
  const auto run = app::identification_run_record(ctx, run_id);
  const auto rows = ctx.store->list_frf_points(run_id);
  const json& m = run.metrics;
  return {{"run_id", run_id},
          {"status", run.status},
          {"partial", run.status == "running"},
          {"detail", run.status_detail},
          {"method", run.config.contains("plan") ? run.config["plan"].value("method", "stepped_sine") : "stepped_sine"},
          {"inputs", run.config.contains("plan") ? run.config["plan"]["inputs"] : json::array()},
          {"outputs", radial_outputs()},
          {"points", app::points_from_rows(rows)},
          {"frf", app::frf_json_from_rows(rows)},
          {"mode", m.value("mode", json(nullptr))},
          {"iso14839_3", m.value("iso14839_3", json(nullptr))},
          {"iso14839_2", m.value("iso14839_2", json(nullptr))},
          {"nonlinear_distortion", m.value("nonlinear_distortion", json(nullptr))},
          {"peak_current_a", m.value("peak_current_a", json(nullptr))},
          {"rig_time_s", m.value("rig_time_s", json(nullptr))},
          {"wall_time_s", m.value("wall_time_s", json(nullptr))},
          {"progress", m.value("progress", json(nullptr))}};
}

json stored_progress_json(const app::AppContext& ctx, std::int64_t run_id) {
  const auto run = app::identification_run_record(ctx, run_id);
  json out = run.metrics.value("progress", json::object());
  out["run_id"] = run_id;
  out["status"] = run.status;
  if (!out.contains("detail")) out["detail"] = run.status_detail;
  return out;
}

void StreamIdentificationAnnouncer::progress(const app::JobProgress& progress) {
  json msg = progress_json(progress);
  msg["op"] = "ident_progress";
  hub_.broadcast(msg);
}

void StreamIdentificationAnnouncer::point(std::int64_t run_id, const rt::excite::PointRecord& record, std::uint32_t index) {
  json msg = app::point_json(record, index);
  msg["op"] = "ident_point";
  msg["run_id"] = run_id;
  hub_.broadcast(msg);
}

void StreamIdentificationAnnouncer::done(std::int64_t run_id, app::JobStatus status, const std::string& detail,
                                         const json& metrics) {
  json msg = {{"op", "ident_done"}, {"run_id", run_id}, {"status", app::to_string(status)}, {"detail", detail}};
  if (metrics.is_object())
    for (const char* key : {"mode", "iso14839_3", "iso14839_2"}) msg[key] = metrics.value(key, json(nullptr));
  hub_.broadcast(msg);
}

json StreamIdentificationAnnouncer::progress_document(const app::JobProgress& progress) const {
  return progress_json(progress);
}

}  // namespace server::api
