// GET /api/openapi.json, generated from the router's table so every route is described.
#include <mutex>
#include <set>

#include "server/api/routes.hpp"
#include "server/app/app_context.hpp"
#include "server/http/problem.hpp"

namespace server::api {

using app::kSoftwareVersion;

using nlohmann::json;

namespace {
json problem_ref() { return {{"$ref", "#/components/responses/Problem"}}; }

json build_openapi(const http::Router& router) {
  json paths = json::object();
  for (const auto& route : router.routes()) {
    json op = {{"summary", route.doc.summary}, {"operationId", route.method + " " + route.pattern}};
    json params = json::array();
    std::size_t at = 0;
    while ((at = route.pattern.find('{', at)) != std::string::npos) {
      const auto end = route.pattern.find('}', at);
      params.push_back({{"name", route.pattern.substr(at + 1, end - at - 1)},
                        {"in", "path"},
                        {"required", true},
                        {"schema", {{"type", "integer"}, {"minimum", 1}}}});
      at = end;
    }
    for (const auto& q : route.doc.query_params)
      params.push_back({{"name", q}, {"in", "query"}, {"required", false}, {"schema", {{"type", "string"}}}});
    if (!params.empty()) op["parameters"] = params;
    if (!route.doc.request_example.empty()) {
      json example;
      try {
        example = json::parse(route.doc.request_example);
      } catch (const json::exception&) {
        example = route.doc.request_example;
      }
      op["requestBody"] = {{"required", false},
                           {"content", {{"application/json", {{"schema", {{"type", "object"}}}, {"example", example}}}}}};
    }
    json responses = {{route.method == "POST" || route.method == "PUT" ? "2XX" : "200",
                       {{"description", "success"}, {"content", {{"application/json", {{"schema", {{"type", "object"}}}}}}}}}};
    std::set<int> errors(route.doc.error_statuses.begin(), route.doc.error_statuses.end());
    if (route.access != http::Access::public_) errors.insert(401);
    if (route.access == http::Access::operator_role || route.access == http::Access::operator_control) errors.insert(403);
    if (route.access == http::Access::operator_control) errors.insert(409);
    if (route.method == "POST" || route.method == "PUT") {
      errors.insert(400);
      errors.insert(413);
      errors.insert(415);
    }
    for (int e : errors) responses[std::to_string(e)] = problem_ref();
    op["responses"] = responses;
    if (route.access != http::Access::public_) op["security"] = json::array({{{"bearer", json::array()}}});
    const char* access = route.access == http::Access::public_ ? "public"
                         : route.access == http::Access::viewer ? "viewer"
                         : route.access == http::Access::operator_role ? "operator"
                                                                       : "operator holding control";
    op["x-access"] = access;
    op["x-runs-on"] = route.execution == http::Execution::job    ? "job pool"
                      : route.execution == http::Execution::read ? "read pool"
                                                                 : "io thread";
    std::string method = route.method;
    for (auto& c : method) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    paths[route.pattern][method] = op;
  }
  paths["/api/stream"]["get"] = {
      {"summary", "WebSocket upgrade: telemetry (binary frames) and events/state/job messages (JSON). "
                  "Token via subprotocol 'bearer.<token>' (with 'bc.stream.v1') or ?token=. See docs/api.md."},
      {"operationId", "GET /api/stream"},
      {"parameters", json::array({{{"name", "token"}, {"in", "query"}, {"required", false}, {"schema", {{"type", "string"}}}}})},
      {"responses", {{"101", {{"description", "switching protocols"}}}, {"401", problem_ref()}, {"403", problem_ref()}}},
      {"x-access", "viewer"}};
  return {{"openapi", "3.0.3"},
          {"info", {{"title", "bc-server: commissioning of a fully levitated bearingless machine"},
                    {"version", kSoftwareVersion},
                    {"description", "REST for every commissioning step; SI units; errors are RFC 9457 problem+json."}}},
          {"servers", json::array({{{"url", "/"}}})},
          {"paths", paths},
          {"components",
           {{"securitySchemes", {{"bearer", {{"type", "http"}, {"scheme", "bearer"}}}}},
            {"responses",
             {{"Problem",
               {{"description", "RFC 9457 problem details"},
                {"content",
                 {{"application/problem+json",
                   {{"schema",
                     {{"type", "object"},
                      {"properties",
                       {{"type", {{"type", "string"}}},
                        {"title", {{"type", "string"}}},
                        {"status", {{"type", "integer"}}},
                        {"detail", {{"type", "string"}}},
                        {"instance", {{"type", "string"}}},
                        {"field", {{"type", "string"}}}}}}}}}}}}}}}}}};
}
}  // namespace

void register_openapi_route(http::Router& router) {
  struct Cache {
    std::once_flag once;
    std::string text;
  };
  auto cache = std::make_shared<Cache>();
  router.add({"GET", "/api/openapi.json", http::Access::public_, http::Execution::io_thread,
              [&router, cache](http::ApiRequest&) {
                // Built on first use: by then every route is registered.
                std::call_once(cache->once, [&] { cache->text = build_openapi(router).dump(); });
                return http::ApiResponse::json(200, cache->text);
              },
              {"This OpenAPI 3 description.", "", {}, {}}});
}

}  // namespace server::api
