// GET /api/reports/commissioning: the commissioning report as HTML (default) or JSON.
#include <algorithm>
#include <cstdint>
#include <sstream>

#include "server/api/routes.hpp"
#include "server/app/report_service.hpp"
#include "server/http/json_body.hpp"
#include "server/http/problem.hpp"

namespace server::api {

namespace {

/// `runs`: run ids separated by commas, each a positive integer, each at most once.
std::vector<std::int64_t> parse_report_runs(const std::string& text) {
  std::vector<std::int64_t> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) throw ApiError(400, "query parameter 'runs' holds an empty item (runs=12,15)", "runs");
    const auto id = http::parse_query_int("runs", item, 1, INT64_MAX);
    if (std::find(out.begin(), out.end(), id) != out.end())
      throw ApiError(400, "query parameter 'runs' names run " + item + " more than once", "runs");
    out.push_back(id);
  }
  if (out.empty()) throw ApiError(400, "query parameter 'runs' is empty", "runs");
  return out;
}

}  // namespace

void register_report_routes(http::Router& router, AppContext& ctx) {
  router.add({"GET", "/api/reports/commissioning", http::Access::viewer, http::Execution::read,
              [&ctx](ApiRequest& r) {
                http::reject_unknown_query(r, {"format", "model_id", "gainset_id", "runs"});
                const auto format = r.query_param("format").value_or("html");
                if (format != "html" && format != "json")
                  throw ApiError(422, "query parameter 'format' must be html or json (got '" + format + "')", "format");
                ReportSelection selection;
                if (auto v = r.query_param("model_id")) selection.model_id = http::parse_query_int("model_id", *v, 1, INT64_MAX);
                if (auto v = r.query_param("gainset_id")) selection.gainset_id = http::parse_query_int("gainset_id", *v, 1, INT64_MAX);
                if (auto v = r.query_param("runs")) selection.run_ids = parse_report_runs(*v);
                const json report = commissioning_report(ctx, selection, now_ns());
                if (format == "json") return ApiResponse::json(200, report.dump());
                ApiResponse res;
                res.status = 200;
                res.content_type = "text/html; charset=utf-8";
                res.body = commissioning_report_html(report);
                return res;
              },
              {"The commissioning report from stored records: the model (current or model_id) with provenance and "
               "lineage, the gain set (active or gainset_id), the latest liftup_sim, liftup, identification and rotation "
               "runs (or those in runs, comma-separated ids, one per kind) with stored metrics and verdicts, the campaign's "
               "events, the software version and the SHA-256 of each configuration file of the server's start. format=html "
               "(default; self-contained, printable to A4) or json (the same content as data). A section without its "
               "record says missing with the reason.",
               "", {"format", "model_id", "gainset_id", "runs"}, {400, 404, 422}}});
}

}  // namespace server::api
