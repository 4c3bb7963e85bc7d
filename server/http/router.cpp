#include "server/http/router.hpp"

#include <sstream>

#include "server/http/problem.hpp"

namespace server::http {

namespace {
std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::string current;
  for (char c : path) {
    if (c == '/') {
      if (!current.empty()) parts.push_back(current);
      current.clear();
    } else {
      current.push_back(c);
    }
  }
  if (!current.empty()) parts.push_back(current);
  return parts;
}
}  // namespace

void Router::add(Route route) { routes_.push_back(std::move(route)); }

bool Router::match_pattern(const std::string& pattern, const std::string& path,
                           std::map<std::string, std::string>& params) {
  const auto pat = split_path(pattern);
  const auto seg = split_path(path);
  if (pat.size() != seg.size()) return false;
  std::map<std::string, std::string> found;
  for (std::size_t i = 0; i < pat.size(); ++i) {
    const auto& p = pat[i];
    if (p.size() > 2 && p.front() == '{' && p.back() == '}') {
      found[p.substr(1, p.size() - 2)] = seg[i];
    } else if (p != seg[i]) {
      return false;
    }
  }
  params = std::move(found);
  return true;
}

const Route& Router::match(ApiRequest& request) const {
  bool path_known = false;
  std::string allowed;
  for (const auto& route : routes_) {
    std::map<std::string, std::string> params;
    if (!match_pattern(route.pattern, request.path, params)) continue;
    path_known = true;
    if (route.method == request.method ||
        (request.method == "HEAD" && route.method == "GET")) {
      request.path_params = std::move(params);
      return route;
    }
    allowed += (allowed.empty() ? "" : ", ") + route.method;
  }
  if (path_known)
    throw ApiError(405, "method " + request.method + " not allowed on " + request.path +
                            " (allowed: " + allowed + ")");
  throw ApiError(404, "no such endpoint: " + request.path);
}

ApiResponse run_route(const Route& route, ApiRequest& request, const Authorizer& authorize,
                      const ProblemMapper& to_problem) {
  try {
    if (route.access != Access::public_) authorize(request, route.access);
    return route.handler(request);
  } catch (...) {
    return to_problem(std::current_exception(), request.path);
  }
}

ApiResponse run_route(const Route& route, ApiRequest& request, const Authorizer& authorize) {
  return run_route(route, request, authorize, problem_from_exception);
}

}  // namespace server::http
