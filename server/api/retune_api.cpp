// POST /api/retune: fit the model to an identification and redesign LQR with the bending mode (a job).
#include "server/app/app_context.hpp"
#include "server/app/identification_retune.hpp"
#include "server/http/json_body.hpp"

namespace server::app {

using http::ApiRequest;
using http::ApiResponse;

void register_retune_routes(http::Router& router, AppContext& ctx) {
  router.add({"POST", "/api/retune", http::Access::operator_control, http::Execution::job,
              [&ctx](ApiRequest& r) {
                const auto body = http::parse_json_object_body(r);
                return ApiResponse::json(201, retune_from_identification(ctx, body, r.principal->name).dump());
              },
              {"Retune from an identification: fit K_x, K_i per bearing and the bending mode to its FRF (new model version, "
               "lineage rig_identified, with the fit residual), redesign LQR with the flexible mode (new gain set); answers "
               "fit parameters, predicted closed-loop poles, stability, sensitivity peak and ISO 14839-3 zone. "
               "Activate with POST /api/gainsets/{id}/activate.",
               R"({"identification_run_id":12,"max_output_deviation_m":2.5e-5,"max_input_a":2.0})", {}, {404, 409, 422}}});
}

}  // namespace server::app
