#pragma once
/// @file
/// Route registration, one function per API module (server/api/*_api.cpp). Each handler parses
/// the request (server/http/json_body.hpp), calls the domain (server/app) and maps its answer to
/// JSON; what the domain throws becomes a problem response in server/api/problems.cpp.

#include <nlohmann/json.hpp>

#include "server/app/app_context.hpp"
#include "server/http/problem.hpp"
#include "server/http/router.hpp"

namespace server::api {

// Every API module maps the domain to HTTP: the domain's names and the request and response
// types are used unqualified there.
using namespace server::app;
using nlohmann::json;
using http::ApiError;
using http::ApiRequest;
using http::ApiResponse;

void register_system_routes(http::Router& router, app::AppContext& ctx);
void register_model_routes(http::Router& router, app::AppContext& ctx);
void register_design_routes(http::Router& router, app::AppContext& ctx);
void register_run_routes(http::Router& router, app::AppContext& ctx);
void register_rig_routes(http::Router& router, app::AppContext& ctx);
void register_simulation_routes(http::Router& router, app::AppContext& ctx);
void register_identification_routes(http::Router& router, app::AppContext& ctx);
void register_retune_routes(http::Router& router, app::AppContext& ctx);
void register_storage_routes(http::Router& router, app::AppContext& ctx);
void register_report_routes(http::Router& router, app::AppContext& ctx);
/// GET /api/openapi.json: registered last, describes every route in `router`.
void register_openapi_route(http::Router& router);

}  // namespace server::api
