// Step IV: POST /api/simulations/liftup — lift-up in virtual time on the design model, stored as a run.
#include <algorithm>

#include "server/api/routes.hpp"
#include "server/app/app_context.hpp"
#include "server/app/liftup_simulation.hpp"
#include "server/http/json_body.hpp"
#include "server/http/problem.hpp"

namespace server::api {

namespace {

ApiResponse post_liftup_simulation(AppContext& ctx, ApiRequest& r) {
  const json body = http::parse_json_object_body(r);
  http::reject_unknown_fields(body, {"gainset_id", "duration_s", "profile", "ramp_s"});
  LiftupSimulationRequest request;
  request.gain_set_id = http::optional_id(body, "gainset_id");
  if (auto v = http::optional_number(body, "duration_s")) {
    http::check_range("duration_s", *v, 0.3, 5.0);
    request.options.duration_s = *v;
  }
  request.profile = http::optional_string(body, "profile").value_or("step");
  if (request.profile != "step" && request.profile != "ramp")
    throw ApiError(422, "field 'profile' must be step or ramp (got '" + request.profile + "')", "profile");
  request.options.profile = request.profile == "ramp" ? rt::control::LiftProfile::ramp : rt::control::LiftProfile::step;
  if (auto v = http::optional_number(body, "ramp_s")) {
    http::check_range("ramp_s", *v, 0.001, 2.0);
    request.options.ramp_time_s = *v;
  }
  const LiftupSimulation sim = simulate_liftup(ctx, request, r.principal->name);
  const auto& t = sim.result.traces;
  const std::size_t total = t.time_s.size();
  const auto& channels = liftup_simulation_channels();

  // Traces for the response, decimated by simple subsampling to at most 2000 points.
  const std::size_t step = std::max<std::size_t>(1, (total + 1999) / 2000);
  json traces = {{"t_s", json::array()}};
  for (const char* name : channels) traces[name] = json::array();
  for (std::size_t k = 0; k < total; k += step) {
    traces["t_s"].push_back(t.time_s[k]);
    for (std::size_t c = 0; c < channels.size(); ++c) traces[channels[c]].push_back(liftup_trace_value(t, c, k));
  }
  json out = {{"run_id", sim.run_id}, {"gainset_id", sim.gain_set_id}, {"model_id", sim.model_id}, {"passed", sim.result.pass},
              {"metrics", sim.metrics}, {"traces", traces}, {"trace_decimation", step}};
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
