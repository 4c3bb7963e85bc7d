// POST /api/retune: fit the model to an identification and redesign LQR with the bending mode (a job).
#include "server/api/routes.hpp"
#include "server/app/app_context.hpp"
#include "server/app/identification_retune.hpp"
#include "server/http/json_body.hpp"
#include "server/http/problem.hpp"

namespace server::api {

namespace {

double number_field(const nlohmann::json& body, const char* field, double fallback, double min, double max) {
  const auto v = http::optional_number(body, field);
  if (!v) return fallback;
  http::check_range(field, *v, min, max);
  return *v;
}

/// The POST /api/retune body (400 wrong type or missing, 422 out of range, naming the field).
RetuneInput parse_retune_request(const nlohmann::json& body) {
  http::reject_unknown_fields(body, {"identification_run_id", "max_output_deviation_m", "max_input_a", "integral_weight",
                                     "observer_input_noise_a", "observer_sensor_noise_m", "name"});
  const auto run_id = http::optional_id(body, "identification_run_id");
  if (!run_id) throw ApiError(400, "field 'identification_run_id' is required", "identification_run_id");
  RetuneInput in;
  in.identification_run_id = *run_id;
  auto& d = in.design;
  d.max_output_deviation_m = number_field(body, "max_output_deviation_m", d.max_output_deviation_m, 1e-7, 1e-3);
  d.max_input_a = number_field(body, "max_input_a", d.max_input_a, 0.01, 100.0);
  d.integral_weight = number_field(body, "integral_weight", d.integral_weight, 0.0, 1e15);
  d.observer_input_noise_a = number_field(body, "observer_input_noise_a", d.observer_input_noise_a, 1e-6, 100.0);
  d.observer_sensor_noise_m = number_field(body, "observer_sensor_noise_m", d.observer_sensor_noise_m, 1e-10, 1e-4);
  in.name = http::optional_string(body, "name").value_or("retune");
  if (in.name.empty() || in.name.size() > 64) throw ApiError(422, "field 'name' must be 1..64 characters", "name");
  return in;
}

}  // namespace

void register_retune_routes(http::Router& router, AppContext& ctx) {
  router.add({"POST", "/api/retune", http::Access::operator_control, http::Execution::job,
              [&ctx](ApiRequest& r) {
                const auto body = http::parse_json_object_body(r);
                return ApiResponse::json(201, retune_from_identification(ctx, parse_retune_request(body), r.principal->name).dump());
              },
              {"Retune from an identification: fit K_x, K_i per bearing and the bending mode to its FRF (new model version, "
               "lineage rig_identified, with the fit residual), redesign LQR with the flexible mode (new gain set); answers "
               "fit parameters, predicted closed-loop poles, stability, sensitivity peak and ISO 14839-3 zone. "
               "Activate with POST /api/gainsets/{id}/activate.",
               R"({"identification_run_id":12,"max_output_deviation_m":2.5e-5,"max_input_a":2.0})", {}, {404, 409, 422}}});
}

}  // namespace server::api
