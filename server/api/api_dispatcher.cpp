#include "server/api/api_dispatcher.hpp"

#include <iostream>

#include "db/store.hpp"
#include "server/api/problems.hpp"
#include "server/api/routes.hpp"
#include "server/auth/authenticator.hpp"
#include "server/http/problem.hpp"
#include "server/jobs/job_pool.hpp"
#include "server/stream/stream_hub.hpp"

namespace server::api {

namespace {
std::filesystem::path choose_web_root(const std::string& web_dir) {
  // A UI with a build step serves web/dist; plain ES modules serve web/ itself.
  std::filesystem::path root(web_dir);
  if (std::filesystem::exists(root / "dist" / "index.html")) return root / "dist";
  return root;
}
}  // namespace

ApiDispatcher::ApiDispatcher(app::AppContext& ctx) : ctx_(ctx), static_files_(choose_web_root(ctx.config.web_dir)) {
  register_system_routes(router_, ctx_);
  register_model_routes(router_, ctx_);
  register_design_routes(router_, ctx_);
  register_run_routes(router_, ctx_);
  register_rig_routes(router_, ctx_);
  register_simulation_routes(router_, ctx_);
  register_identification_routes(router_, ctx_);
  register_retune_routes(router_, ctx_);
  register_storage_routes(router_, ctx_);
  register_report_routes(router_, ctx_);
  register_openapi_route(router_);
}

http::ApiResponse ApiDispatcher::handle(http::ApiRequest request) {
  http::ApiResponse result;
  dispatch(std::move(request), [&result](http::ApiResponse r) { result = std::move(r); });
  return result;
}

void ApiDispatcher::dispatch(http::ApiRequest request, std::function<void(http::ApiResponse)> done) {
  const bool api = request.path == "/api" || request.path.rfind("/api/", 0) == 0;
  if (!api) {
    try {
      if (request.method != "GET" && request.method != "HEAD")
        throw http::ApiError(405, "static files are read-only (method " + request.method + ")");
      if (auto file = static_files_.serve(request.path)) return done(std::move(*file));
      throw http::ApiError(404, "no such file: " + request.path);
    } catch (...) {
      return done(problem_for(std::current_exception(), request.path));
    }
  }
  const http::Route* route = nullptr;
  try {
    route = &router_.match(request);
  } catch (...) {
    return done(problem_for(std::current_exception(), request.path));
  }
  auto authorize = [this](http::ApiRequest& r, http::Access a) { ctx_.auth->authorize(r, a); };
  jobs::JobPool* pool = route->execution == http::Execution::job    ? ctx_.jobs
                        : route->execution == http::Execution::read ? ctx_.reads
                                                                     : nullptr;
  if (pool == nullptr) return done(http::run_route(*route, request, authorize, problem_for));
  // Authorise on the I/O thread (cheap, and a refused request never occupies a worker).
  try {
    authorize(request, route->access);
  } catch (...) {
    return done(problem_for(std::current_exception(), request.path));
  }
  const std::string kind = route->method + " " + route->pattern;
  const std::string actor = request.principal ? request.principal->name : "";
  auto shared_request = std::make_shared<http::ApiRequest>(std::move(request));
  auto shared_done = std::make_shared<std::function<void(http::ApiResponse)>>(std::move(done));
  const auto id = pool->submit(kind, actor, [route, shared_request, shared_done] {
    http::ApiResponse response;
    try {
      jobs::JobPool::check_stop();  // cancelled while it was queued
      response = route->handler(*shared_request);
    } catch (const jobs::JobStopped&) {
      (*shared_done)(problem_for(std::current_exception(), shared_request->path));
      throw;  // the job's record: cancelled, or failed at its time limit
    } catch (...) {
      response = problem_for(std::current_exception(), shared_request->path);
    }
    const bool failed = response.status >= 400;
    const std::string detail = failed ? response.body : "";
    (*shared_done)(std::move(response));
    if (failed) throw std::runtime_error(detail);  // marks the job failed in its record
  });
  if (!id) {
    (*shared_done)(http::problem_response(503, pool == ctx_.jobs ? "job queue is full; retry later"
                                                                 : "the server is busy with other large reads; retry later",
                                          "", shared_request->path));
  }
}

http::Principal ApiDispatcher::authorize_stream(const http::ApiRequest& upgrade, std::string& selected) {
  if (upgrade.path != "/api/stream") throw http::ApiError(404, "no WebSocket endpoint at " + upgrade.path);
  const std::string origin = upgrade.header("origin");
  if (!origin.empty()) {
    const std::string port = std::to_string(port_);
    bool allowed = origin == "http://" + ctx_.config.bind_address + ":" + port ||
                   origin == "http://localhost:" + port || origin == "http://127.0.0.1:" + port;
    for (const auto& o : ctx_.config.allowed_origins) allowed = allowed || o == origin;
    if (!allowed) throw http::ApiError(403, "WebSocket Origin '" + origin + "' is not allowed");
  }
  // Token: "bearer.<token>" among the offered subprotocols, else ?token=.
  std::string token;
  const std::string protocols = upgrade.header("sec-websocket-protocol");
  bool offered_v1 = false;
  std::size_t start = 0;
  while (start <= protocols.size()) {
    auto comma = protocols.find(',', start);
    if (comma == std::string::npos) comma = protocols.size();
    std::string item = protocols.substr(start, comma - start);
    while (!item.empty() && item.front() == ' ') item.erase(item.begin());
    while (!item.empty() && item.back() == ' ') item.pop_back();
    if (item == "bc.stream.v1") offered_v1 = true;
    if (item.rfind("bearer.", 0) == 0) token = item.substr(7);
    start = comma + 1;
  }
  if (token.empty()) token = upgrade.query_param("token").value_or("");
  if (token.empty())
    throw http::ApiError(401, "WebSocket needs a token: subprotocol 'bearer.<token>' or ?token=");
  auto who = ctx_.auth->authenticate_token(token);
  selected = offered_v1 ? "bc.stream.v1" : "";
  if (selected.empty() && !protocols.empty()) {
    // A browser fails the handshake if it offered subprotocols and none is selected.
    throw http::ApiError(400, "offer subprotocol 'bc.stream.v1' along with 'bearer.<token>'");
  }
  return who;
}

stream::StreamSink& ApiDispatcher::stream_sink() { return *ctx_.hub; }

}  // namespace server::api
