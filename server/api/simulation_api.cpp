// Step IV: POST /api/simulations/liftup — lift-up in virtual time on the design model, stored as a run.
#include <algorithm>
#include <cmath>
#include <iterator>

#include "config/loader/machine_config.hpp"
#include "db/errors.hpp"
#include "db/store.hpp"
#include "rt/bus/design_model/design_model_bus.hpp"
#include "rt/loop/liftup.hpp"
#include "server/api/routes.hpp"
#include "server/app/gainset_service.hpp"
#include "server/app/liftup_requirements.hpp"
#include "server/app/model_service.hpp"
#include "server/app/app_context.hpp"
#include "server/app/loop_config.hpp"
#include "server/http/json_body.hpp"
#include "server/http/problem.hpp"
#include "server/jobs/job_pool.hpp"

namespace server::api {

using namespace server::app;  // the domain this module maps to HTTP

using nlohmann::json;
using http::ApiError;
using http::ApiRequest;
using http::ApiResponse;

namespace {

json end_metrics_json(const rt::loop::EndMetrics& e) {
  return {{"overshoot_m", e.overshoot_m},
          {"settling_time_s", e.settling_time_s},
          {"peak_current_a", e.peak_current_a},
          {"steady_rms_current_a", e.steady_rms_current_a},
          {"final_error_m", e.final_error_m}};
}

const char* kSimChannels[] = {"x_d_m",        "y_d_m",        "x_nd_m",      "y_nd_m",
                              "i_meas_d_d_a", "i_meas_q_d_a", "i_meas_d_nd_a", "i_meas_q_nd_a",
                              "i_ref_d_d_a",  "i_ref_q_d_a",  "i_ref_d_nd_a", "i_ref_q_nd_a"};

double trace_value(const rt::loop::LiftupTraces& t, std::size_t channel, std::size_t k) {
  if (channel < 4) return t.position_m[channel][k];
  if (channel < 8) return t.current_dq_a[(channel - 4) / 2][(channel - 4) % 2][k];
  return t.current_ref_dq_a[(channel - 8) / 2][(channel - 8) % 2][k];
}

ApiResponse post_liftup_simulation(AppContext& ctx, ApiRequest& r) {
  const json body = http::parse_json_object_body(r);
  http::reject_unknown_fields(body, {"gainset_id", "duration_s", "profile", "ramp_s"});
  db::GainSetRecord gs;
  if (auto id = http::optional_id(body, "gainset_id")) {
    try {
      gs = ctx.store->get_gain_set(*id);
    } catch (const db::NotFound& e) {
      throw ApiError(404, e.what(), "gainset_id");
    }
  } else {
    auto active = ctx.store->active_gain_set();
    if (!active) throw ApiError(400, "field 'gainset_id' is required (no gain set is active)", "gainset_id");
    gs = *active;
  }
  rt::loop::LiftupOptions options;
  if (auto v = http::optional_number(body, "duration_s")) {
    http::check_range("duration_s", *v, 0.3, 5.0);
    options.duration_s = *v;
  }
  const auto profile = http::optional_string(body, "profile").value_or("step");
  if (profile != "step" && profile != "ramp") throw ApiError(422, "field 'profile' must be step or ramp (got '" + profile + "')", "profile");
  options.profile = profile == "ramp" ? rt::control::LiftProfile::ramp : rt::control::LiftProfile::step;
  if (auto v = http::optional_number(body, "ramp_s")) {
    http::check_range("ramp_s", *v, 0.001, 2.0);
    options.ramp_time_s = *v;
  }
  // Step IV simulates the design model the gain set was designed on (the run records it).
  CurrentModel model{ctx.store->get_model(gs.model_id), {}};
  model.parameters = cfg::parse_machine_parameters(model.record.parameters);
  const auto radial = radial_gain_set_from_record(gs);
  const auto axial = axial_gains_from_record(gs);
  rt::bus::DesignModelBusConfig bus_config;
  bus_config.machine = model.parameters;
  rt::bus::DesignModelBus bus(bus_config);
  const auto requirements = liftup_requirements_for(model.parameters, model.record.id);
  if (ctx.jobs) ctx.jobs->report_progress(0.1);
  const auto result =
      rt::loop::run_liftup(bus, loop_config_for(model.parameters), radial, axial, options, requirements.limits);
  if (ctx.jobs) ctx.jobs->report_progress(0.7);

  json metrics = {{"ends", json::array({end_metrics_json(result.ends[0]), end_metrics_json(result.ends[1])})},
                  {"pass", result.pass},
                  {"failures", result.failures},
                  {"requirements", requirements_json(requirements, result)},
                  {"reached_levitation", result.reached_levitation},
                  {"final_state", rt::control::to_string(result.final_state)},
                  {"trip_cause", rt::control::to_string(result.trip_cause)},
                  {"simulated_time_s", result.simulated_time_s},
                  {"wall_time_s", result.wall_time_s}};
  db::RunStart start;
  start.kind = "liftup_sim";
  start.gain_set_id = gs.id;
  start.model_id = model.record.id;
  start.config = {{"bus", "design_model"}, {"profile", profile}, {"ramp_s", options.ramp_time_s},
                  {"duration_s", options.duration_s}, {"actor", r.principal->name}};
  start.software_version = kSoftwareVersion;
  for (const char* name : kSimChannels) start.channels.push_back({name, name[0] == 'i' ? "A" : "m"});
  start.sample_rate_hz = 1.0 / model.parameters.sample_time_s;
  auto run = ctx.store->begin_run(start);
  const auto& t = result.traces;
  const std::size_t total = t.time_s.size();
  const std::size_t channels = std::size(kSimChannels);
  for (std::size_t first = 0; first < total; first += 2000) {
    const std::size_t count = std::min<std::size_t>(2000, total - first);
    db::ChunkInput chunk;
    chunk.first_sample = static_cast<std::int64_t>(first);
    chunk.t0_ns = run.started_ns + static_cast<std::int64_t>(std::llround(t.time_s[first] * 1e9));
    chunk.count = static_cast<std::int64_t>(count);
    chunk.data.resize(channels * count);
    for (std::size_t c = 0; c < channels; ++c)
      for (std::size_t k = 0; k < count; ++k)
        chunk.data[c * count + k] = static_cast<float>(trace_value(t, c, first + k));
    ctx.store->append_chunk(run.id, std::move(chunk));
  }
  run = ctx.store->finish_run(run.id, "completed", metrics);
  ctx.log_event("run", r.principal->name, {{"action", "liftup_simulated"}, {"gain_set_id", gs.id}, {"pass", result.pass}}, run.id);

  // Traces for the response, decimated by simple subsampling to at most 2000 points.
  const std::size_t step = std::max<std::size_t>(1, (total + 1999) / 2000);
  json traces = {{"t_s", json::array()}};
  for (const char* name : kSimChannels) traces[name] = json::array();
  for (std::size_t k = 0; k < total; k += step) {
    traces["t_s"].push_back(t.time_s[k]);
    for (std::size_t c = 0; c < channels; ++c) traces[kSimChannels[c]].push_back(trace_value(t, c, k));
  }
  json out = {{"run_id", run.id}, {"gainset_id", gs.id}, {"model_id", model.record.id}, {"passed", result.pass},
              {"metrics", metrics}, {"traces", traces}, {"trace_decimation", step}};
  return ApiResponse::json(201, out.dump());
}

}  // namespace

void register_simulation_routes(http::Router& router, AppContext& ctx) {
  router.add({"POST", "/api/simulations/liftup", http::Access::operator_control, http::Execution::job,
              [&ctx](ApiRequest& r) { return post_liftup_simulation(ctx, r); },
              {"Step IV: lift-up in virtual time on the design model (10)+(11) with gravity and the backup stop; "
               "traces + metrics (overshoot, settling, peak and steady RMS current per end, pass/fail), stored as a liftup_sim run.",
               R"({"gainset_id":1,"duration_s":0.8,"profile":"step"})", {}, {404, 422, 503}}});
}

}  // namespace server::api
