// Steps II-III: POST /api/designs (job pool); gain sets: list, get, activate.
#include "config/loader/machine_config.hpp"
#include "db/errors.hpp"
#include "db/store.hpp"
#include "rt/design/radial_design.hpp"
#include "server/api/routes.hpp"
#include "server/app/design_service.hpp"
#include "server/app/gainset_service.hpp"
#include "server/app/json_matrix.hpp"
#include "server/app/model_service.hpp"
#include "server/app/app_context.hpp"
#include "server/app/rig_service.hpp"
#include "server/http/json_body.hpp"
#include "server/http/problem.hpp"

namespace server::api {

namespace {

rt::design::PlacementMethod parse_placement(const std::optional<std::string>& text, const char* field) {
  if (!text || *text == "automatic") return rt::design::PlacementMethod::automatic;
  if (*text == "schur") return rt::design::PlacementMethod::schur;
  if (*text == "robust") return rt::design::PlacementMethod::robust;
  throw ApiError(422, std::string("field '") + field + "' must be automatic, schur or robust (got '" + *text + "')", field);
}

/// Kalman predictor by default; the paper's factor observer when "observer_method" says so or, without
/// it, when a pole-placement observer field is given (requests written before the Kalman default).
void parse_observer_method(const json& body, rt::design::RadialDesignRequest& req) {
  const char* placement_field = nullptr;
  for (const char* f : {"observer_factor", "observer_poles", "observer_placement_method"})
    if (!placement_field && body.contains(f)) placement_field = f;
  const char* kalman_field = nullptr;
  for (const char* f : {"observer_process_noise_a", "observer_sensor_noise_m"})
    if (!kalman_field && body.contains(f)) kalman_field = f;
  if (auto text = http::optional_string(body, "observer_method")) {
    if (!rt::design::parse_observer_method(*text, req.observer_method))
      throw ApiError(422, "field 'observer_method' must be kalman or pole_placement (got '" + *text + "')", "observer_method");
  } else if (placement_field) {
    req.observer_method = rt::design::ObserverMethod::pole_placement;
  }
  const bool kalman = req.observer_method == rt::design::ObserverMethod::kalman;
  if (kalman && placement_field)
    throw ApiError(422, std::string("field '") + placement_field + "' applies only to observer_method pole_placement", placement_field);
  if (!kalman && kalman_field)
    throw ApiError(422, std::string("field '") + kalman_field + "' applies only to observer_method kalman", kalman_field);
  if (auto v = http::optional_number(body, "observer_process_noise_a")) {
    http::check_range("observer_process_noise_a", *v, 1e-6, 100.0);
    req.observer_process_noise_a = *v;
  }
  if (auto v = http::optional_number(body, "observer_sensor_noise_m")) {
    http::check_range("observer_sensor_noise_m", *v, 1e-12, 1e-3);
    req.observer_sensor_noise_m = *v;
  }
}

ApiResponse post_design(AppContext& ctx, ApiRequest& r) {
  const json body = http::parse_json_object_body(r);
  http::reject_unknown_fields(body, {"method", "m_n", "u_max_a", "integral_weight", "integrator_gain_s",
                                     "observer_factor", "poles", "observer_poles", "placement_method",
                                     "observer_placement_method", "observer_method", "observer_process_noise_a",
                                     "observer_sensor_noise_m", "name", "model_id"});
  const auto method_text = http::optional_string(body, "method");
  if (!method_text) throw ApiError(400, "field 'method' is required (lqr or pole_placement)", "method");
  rt::design::DesignMethod method;
  if (*method_text == "lqr") method = rt::design::DesignMethod::lqr;
  else if (*method_text == "pole_placement") method = rt::design::DesignMethod::pole_placement;
  else throw ApiError(422, "field 'method' must be lqr or pole_placement (got '" + *method_text + "')", "method");

  db::ModelRecord model_record;
  rt::model::MachineParameters params;
  if (auto id = http::optional_id(body, "model_id")) {
    model_record = ctx.store->get_model(*id);
    params = cfg::parse_machine_parameters(model_record.parameters);
  } else {
    auto current = current_model(ctx);
    model_record = current.record;
    params = current.parameters;
  }
  auto req = rt::design::default_request(params, method);
  if (auto v = http::optional_number(body, "m_n")) {
    http::check_range("m_n", *v, 1e-9, 1e-2);
    req.max_output_deviation_m = *v;
  }
  if (auto v = http::optional_number(body, "u_max_a")) {
    http::check_range("u_max_a", *v, 1e-3, 1e3);
    req.max_input_a = *v;
  }
  if (auto v = http::optional_number(body, "integral_weight")) {
    http::check_range("integral_weight", *v, 0.0, 1e15);
    req.integral_weight = *v;
  }
  if (auto v = http::optional_number(body, "integrator_gain_s")) {
    http::check_range("integrator_gain_s", *v, 1e-9, 10.0);
    req.integrator_gain_s = *v;
  }
  if (auto v = http::optional_number(body, "observer_factor")) {
    http::check_range("observer_factor", *v, 1.0, 50.0);
    req.observer_factor = *v;
  }
  if (body.contains("poles")) {
    if (method != rt::design::DesignMethod::pole_placement)
      throw ApiError(422, "field 'poles' applies only to method pole_placement", "poles");
    req.requested_poles = complex_list_from_json(body["poles"], "poles");
  }
  if (body.contains("observer_poles")) req.requested_observer_poles = complex_list_from_json(body["observer_poles"], "observer_poles");
  req.placement_method = parse_placement(http::optional_string(body, "placement_method"), "placement_method");
  req.observer_placement_method = parse_placement(http::optional_string(body, "observer_placement_method"), "observer_placement_method");
  parse_observer_method(body, req);
  const std::string name = http::optional_string(body, "name").value_or(*method_text);

  const auto record = create_design(ctx, {model_record, params}, method, *method_text, req, name, r.principal->name);
  return ApiResponse::json(201, gain_set_json(record, true).dump());
}

}  // namespace

void register_design_routes(http::Router& router, AppContext& ctx) {
  router.add({"POST", "/api/designs", http::Access::operator_control, http::Execution::job,
              [&ctx](ApiRequest& r) { return post_design(ctx, r); },
              {"Steps II-III: LQR (Bryson) or pole-placement design with observer on the current model → a stored gain set.",
               R"({"method":"lqr","m_n":2.5e-5,"u_max_a":2.0,"integral_weight":1e6,"observer_method":"kalman"})", {}, {404, 422, 503}}});

  router.add({"GET", "/api/gainsets", http::Access::viewer, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                http::reject_unknown_query(r, {"model_id", "page_size", "page_token"});
                db::GainSetQuery q;
                if (auto m = r.query_param("model_id")) q.model_id = http::parse_query_int("model_id", *m, 1, INT64_MAX);
                if (auto ps = r.query_param("page_size")) q.page_size = static_cast<int>(http::parse_query_int("page_size", *ps, 1, db::kMaxPageSize));
                if (auto pt = r.query_param("page_token")) q.page_token = *pt;
                db::GainSetPage page;
                try {
                  page = ctx.store->list_gain_sets(q);
                } catch (const db::InvalidArgument& e) {
                  throw ApiError(400, e.what(), "page_token");
                }
                json list = json::array();
                for (const auto& g : page.gain_sets) list.push_back(gain_set_json(g, false));
                return ApiResponse::json(200, json{{"gainsets", list}, {"next_page_token", page.next_page_token}}.dump());
              },
              {"Stored gain sets, newest first (without matrices); filter by model_id; cursor pagination (page_size ≤ 1000, page_token).", "",
               {"model_id", "page_size", "page_token"}, {400, 422}}});

  router.add({"GET", "/api/gainsets/{id}", http::Access::viewer, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                return ApiResponse::json(200, gain_set_json(ctx.store->get_gain_set(http::parse_path_id(r, "id")), true).dump());
              },
              {"One gain set with K, K_I, L (and the design model's Phi, Gamma, C), poles and verdict.", "", {}, {404}}});

  router.add({"POST", "/api/gainsets/{id}/activate", http::Access::operator_control, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                http::reject_unknown_fields(http::parse_json_object_body(r), {});
                const auto gs = ctx.store->get_gain_set(http::parse_path_id(r, "id"));
                const auto current = current_model(ctx);
                const auto verdict = check_gain_set_on_model(gs, current.parameters);
                if (!verdict.stable)
                  throw ApiError(422, "gain set " + std::to_string(gs.id) + " is not stable on the current model " +
                                          std::to_string(current.record.id) + " (closed-loop spectral radius " +
                                          std::to_string(verdict.spectral_radius) + ")", "id");
                if (!ctx.rig) throw ApiError(503, "no rig is running; cannot activate a gain set");
                ctx.rig->activate_gain_set(gs, r.principal->name);  // 409 when the rig state refuses
                ctx.store->activate_gain_set(gs.id, r.principal->name);
                ctx.log_event("gain_set", r.principal->name, {{"action", "activated"}, {"gain_set_id", gs.id}, {"spectral_radius", verdict.spectral_radius}});
                auto updated = ctx.store->get_gain_set(gs.id);
                json out = gain_set_json(updated, false);
                out["check"] = {{"model_id", current.record.id}, {"spectral_radius", verdict.spectral_radius}};
                return ApiResponse::json(200, out.dump());
              },
              {"Make a gain set the rig's active one. 422 unless stable on the current model; 409 unless the rig state allows the switch.", "{}", {}, {404, 422, 503}}});
}

}  // namespace server::api
