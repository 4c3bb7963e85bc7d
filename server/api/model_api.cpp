// Step I: GET /api/model, PUT /api/model, GET /api/models/{id}.
#include "config/loader/machine_config.hpp"
#include "db/store.hpp"
#include "rt/model/discretisation.hpp"
#include "rt/model/radial_model.hpp"
#include "server/api/routes.hpp"
#include "server/app/json_matrix.hpp"
#include "server/app/model_service.hpp"
#include "server/app/app_context.hpp"
#include "server/http/json_body.hpp"
#include "server/http/problem.hpp"

namespace server::api {

json model_json(const db::ModelRecord& record) {
  json out = {{"id", record.id},
              {"name", record.name},
              {"version", record.version},
              {"created", iso_time(record.created_ns)},
              {"in_use", record.in_use},
              {"parent_id", record.parent_id ? json(*record.parent_id) : json(nullptr)},
              {"parameters", record.parameters},
              {"provenance", record.provenance}};
  const auto params = cfg::parse_machine_parameters(record.parameters);
  const auto model = rt::model::build_radial_model(params);
  const auto discrete = rt::model::discretise_zoh(model.continuous, params.sample_time_s);
  out["continuous"] = {{"A", matrix_to_json(model.continuous.a)},
                       {"B", matrix_to_json(model.continuous.b)},
                       {"C", matrix_to_json(model.continuous.c)},
                       {"state_order", "[i_xD, i_yD, i_xND, i_yND (A); q_b (4, m); dq_b (4, m/s)]"}};
  out["discrete"] = {{"sample_time_s", discrete.sample_time_s},
                     {"Phi", matrix_to_json(discrete.phi)},
                     {"Gamma", matrix_to_json(discrete.gamma)},
                     {"C", matrix_to_json(discrete.c)}};
  out["open_loop_poles"] = complex_vector_to_json(eigenvalues(model.continuous.a));
  out["open_loop_poles_unit"] = "rad/s";
  out["open_loop_poles_discrete"] = complex_vector_to_json(eigenvalues(discrete.phi));
  const auto g = rt::model::gravity_holding_currents(params);
  out["gravity_holding_current_a"] = {{"drive_end", g.drive_end_a}, {"non_drive_end", g.non_drive_end_a}};
  return out;
}

void register_model_routes(http::Router& router, AppContext& ctx) {
  router.add({"GET", "/api/model", http::Access::viewer, http::Execution::io_thread,
              [&ctx](ApiRequest&) { return ApiResponse::json(200, model_json(current_model(ctx).record).dump()); },
              {"Current model: parameters with provenance, continuous (A,B,C) and discrete (Phi,Gamma) matrices, open-loop poles.", "", {}, {503}}});

  router.add({"GET", "/api/models/{id}", http::Access::viewer, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                const auto id = http::parse_path_id(r, "id");
                return ApiResponse::json(200, model_json(ctx.store->get_model(id)).dump());
              },
              {"A stored model version.", "", {}, {404}}});

  router.add({"PUT", "/api/model", http::Access::operator_control, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                const json body = http::parse_json_object_body(r);
                if (body.empty()) throw ApiError(400, "request body must hold the machine parameters");
                const auto record = app::create_model_version(ctx, body, r.principal->name);
                return ApiResponse::json(201, model_json(record).dump());
              },
              {"New machine parameters (same schema as config/machine.json; bare numbers allowed) → a new stored model version.",
               R"({"mass_kg": 11.65, "...": "every machine.json key"})", {}, {422}}});
}

}  // namespace server::api
