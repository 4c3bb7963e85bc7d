#pragma once
/// @file
/// Method + path-pattern router with path parameters ("/api/runs/{id}"), the access level each
/// route needs, and the metadata GET /api/openapi.json is generated from (so every route is listed).

#include <exception>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "server/http/api_types.hpp"

namespace server::http {

/// What a route requires of the caller.
enum class Access {
  public_,           ///< no token (health, openapi)
  viewer,            ///< any valid token
  operator_role,     ///< an operator token
  operator_control,  ///< an operator token that holds the control lease
};

/// Where the handler runs.
enum class Execution {
  io_thread,  ///< quick: runs on the connection's I/O thread
  job,        ///< may take long (design, simulation): runs on the job pool, recorded, cancellable
  read,       ///< reads much stored data (sample ranges, exports, long lists): runs on the read pool,
              ///< off the I/O threads, so a trip or a rig command never waits behind it
};

using Handler = std::function<ApiResponse(ApiRequest&)>;

struct RouteDoc {
  std::string summary;
  std::string request_example;   ///< JSON example body ("" = none)
  std::vector<std::string> query_params;
  std::vector<int> error_statuses;  ///< documented error codes besides 401/403
};

struct Route {
  std::string method;
  std::string pattern;
  Access access = Access::viewer;
  Execution execution = Execution::io_thread;
  Handler handler;
  RouteDoc doc;
};

/// Checks the caller for a route's access level: sets request.principal or throws ApiError
/// (401 no/unknown token, 403 wrong role, 409 control held by someone else / not taken).
using Authorizer = std::function<void(ApiRequest&, Access)>;

struct RouteMatch {
  const Route* route = nullptr;
};

class Router {
 public:
  void add(Route route);
  /// Finds the route for method + path, filling request.path_params. Throws ApiError 404 (no such
  /// path) or 405 (path exists with other methods).
  const Route& match(ApiRequest& request) const;
  const std::vector<Route>& routes() const { return routes_; }

 private:
  static bool match_pattern(const std::string& pattern, const std::string& path,
                            std::map<std::string, std::string>& params);
  std::vector<Route> routes_;
};

/// Turns the exception a handler threw into a problem response (server/api/problems.hpp is the
/// application's; problem_from_exception the HTTP layer's own).
using ProblemMapper = std::function<ApiResponse(std::exception_ptr, const std::string& instance)>;

/// Runs auth + handler; every exception becomes problem+json through `to_problem`.
ApiResponse run_route(const Route& route, ApiRequest& request, const Authorizer& authorize,
                      const ProblemMapper& to_problem);
/// The same with the HTTP layer's mapping (problem_from_exception).
ApiResponse run_route(const Route& route, ApiRequest& request, const Authorizer& authorize);

}  // namespace server::http
