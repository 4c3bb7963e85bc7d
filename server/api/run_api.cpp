// Runs: list (filters, cursor pagination), get, samples (min/max decimation), CSV and .mat export.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <utility>

#include "db/csv_export.hpp"
#include "db/errors.hpp"
#include "db/store.hpp"
#include "rt/ident/export/mat_export.hpp"
#include "server/api/run_json.hpp"
#include "server/api/routes.hpp"
#include "server/app/app_context.hpp"
#include "server/api/samples_json_body.hpp"
#include "server/http/json_body.hpp"
#include "server/http/problem.hpp"

namespace server::api {

namespace {

constexpr double kMaxRunOffsetS = 1e8;  // ~3 years: keeps started_ns + offset inside int64
/// Samples per channel a .mat export takes (25 s at 20 kHz): the store reads a range raw into memory
/// (about 40 MB for the 15 channels of a lift-up) and MAT level 5 caps a variable at 2 GiB; longer
/// ranges go to the streamed CSV, or to several .mat windows.
constexpr std::int64_t kMaxMatSamples = 500'000;

bool in_list(const std::string& v, const auto& list) {
  for (const char* item : list)
    if (v == item) return true;
  return false;
}

/// The `channels` query parameter of /samples and both exports: names separated by commas, each at
/// most once (a column twice in a CSV or a .mat variable twice is a request error, refused before
/// any byte of the body is sent).
std::vector<std::string> split_channels(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    if (std::find(out.begin(), out.end(), item) != out.end())
      throw ApiError(400, "query parameter 'channels' names '" + item + "' more than once", "channels");
    out.push_back(item);
  }
  return out;
}

/// Channels and [from, to] (query: names, seconds since the run start) of a run's sample range.
void parse_sample_range(const ApiRequest& r, const db::RunRecord& run, db::SampleQuery& q) {
  if (auto c = r.query_param("channels")) {
    q.channels = split_channels(*c);
    for (const auto& name : q.channels) {
      bool known = false;
      for (const auto& spec : run.channels) known = known || spec.name == name;
      if (!known) throw ApiError(422, "run " + std::to_string(run.id) + " has no channel '" + name + "'", "channels");
    }
  }
  // Bounded before the conversion to ns: a double outside int64 range is UB to cast.
  auto seconds = [&r](const char* name) -> std::optional<std::int64_t> {
    auto text = r.query_param(name);
    if (!text) return std::nullopt;
    const double s = http::parse_query_double(name, *text);
    if (!(s >= -kMaxRunOffsetS && s <= kMaxRunOffsetS))
      throw ApiError(422, std::string("query parameter '") + name + "' must be within ±1e8 s of the run start (got " + *text + ")", name);
    return static_cast<std::int64_t>(s * 1e9);
  };
  if (auto f = seconds("from")) q.from_ns = run.started_ns + *f;
  if (auto t = seconds("to")) q.to_ns = run.started_ns + *t;
  if (q.from_ns && q.to_ns && *q.to_ns < *q.from_ns) throw ApiError(422, "query parameter 'to' must not be before 'from'", "to");
}

/// A .mat export of a sample range: read and written to a private temporary file when it is made
/// (on the read pool, before the answer's first byte, so a failure is a problem response), then
/// sent 1 MiB at a time; the file is removed with the body.
class MatSamplesBody final : public http::BodySource {
 public:
  MatSamplesBody(const db::Store& store, const db::RunRecord& run, db::SampleQuery query) {
    query.max_points = static_cast<int>(kMaxMatSamples);
    db::SampleSeries s = store.read_samples(run.id, query);
    if (s.decimated) throw ApiError(422, "range holds more than " + std::to_string(kMaxMatSamples) + " samples", "to");
    rt::ident::SampleColumns cols;
    cols.sample_rate_hz = s.sample_rate_hz;
    cols.t_s.reserve(s.t_ns.size());
    for (auto ns : s.t_ns) cols.t_s.push_back(static_cast<double>(ns - run.started_ns) * 1e-9);
    for (const auto& c : s.channels) cols.names.push_back(c.name);
    cols.values = std::move(s.values);  // the largest part: not copied (up to ~56 MB)
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() / ("bc-run-" + std::to_string(run.id) + "-" + std::to_string(rd()) + ".mat");
    try {
      rt::ident::write_samples_mat(path_.string(), cols);
      in_.open(path_, std::ios::binary);
      if (!in_) throw std::runtime_error("it cannot be read back");
    } catch (const std::exception& e) {
      std::error_code ec;
      std::filesystem::remove(path_, ec);  // the destructor does not run for a body never made
      throw ApiError(503, std::string("the .mat file could not be written: ") + e.what());
    }
  }
  ~MatSamplesBody() override {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove(path_, ec);
  }
  bool next(std::string& out) override {
    out.resize(1 << 20);
    in_.read(out.data(), static_cast<std::streamsize>(out.size()));
    out.resize(static_cast<std::size_t>(in_.gcount()));
    return !out.empty();
  }

 private:
  std::filesystem::path path_;
  std::ifstream in_;
};

/// The HTTP body of an export: the store's CSV cursor, one stored chunk per piece.
class CsvBody final : public http::BodySource {
 public:
  CsvBody(const db::Store& store, std::int64_t run_id, const std::vector<std::string>& channels)
      : cursor_(store, run_id, channels) {}
  bool next(std::string& out) override { return cursor_.next(out); }

 private:
  db::CsvExport cursor_;
};

}  // namespace

namespace {

/// format=mat: range checked here, on the I/O thread, before any byte is sent (from the run's
/// sample count, without reading samples); the file is built by the body source.
ApiResponse samples_mat_response(AppContext& ctx, const ApiRequest& r, std::int64_t id) {
  auto run = ctx.store->get_run(id);
  if (run.sample_count == 0 || run.sample_rate_hz <= 0.0)
    throw ApiError(409, "run " + std::to_string(id) + " has no samples", "format");
  db::SampleQuery q;
  parse_sample_range(r, run, q);
  const double period_ns = 1e9 / run.sample_rate_hz;
  const std::int64_t first = q.from_ns ? std::max<std::int64_t>(0, static_cast<std::int64_t>(std::ceil((*q.from_ns - run.started_ns) / period_ns)))
                                       : 0;
  const std::int64_t last = q.to_ns ? std::min<std::int64_t>(run.sample_count - 1, static_cast<std::int64_t>(std::floor((*q.to_ns - run.started_ns) / period_ns)))
                                    : run.sample_count - 1;
  const std::int64_t n = std::max<std::int64_t>(0, last - first + 1);
  if (n == 0) throw ApiError(422, "no samples of run " + std::to_string(id) + " in the range", q.to_ns ? "to" : "from");
  if (n > kMaxMatSamples)
    throw ApiError(422, "the range holds " + std::to_string(n) + " samples per channel; a .mat export takes at most " +
                            std::to_string(kMaxMatSamples) + " (" + std::to_string(kMaxMatSamples / run.sample_rate_hz) +
                            " s): narrow from/to, or use format=csv for the whole run", q.to_ns ? "to" : "from");
  ApiResponse res;
  res.status = 200;
  res.content_type = "application/x-matlab-data";
  res.stream = std::make_shared<MatSamplesBody>(*ctx.store, run, std::move(q));
  res.headers.emplace_back("Content-Disposition", "attachment; filename=\"run-" + std::to_string(id) + ".mat\"");
  return res;
}

}  // namespace

json run_json(const db::RunRecord& r) {
  json channels = json::array();
  for (const auto& c : r.channels) channels.push_back({{"name", c.name}, {"unit", c.unit}});
  auto opt = [](const std::optional<std::int64_t>& v) { return v ? json(*v) : json(nullptr); };
  return {{"id", r.id},
          {"kind", r.kind},
          {"status", r.status},
          {"status_detail", r.status_detail},
          {"started", iso_time(r.started_ns)},
          {"started_ns", r.started_ns},
          {"ended", r.ended_ns ? json(iso_time(*r.ended_ns)) : json(nullptr)},
          {"ended_ns", opt(r.ended_ns)},
          {"gainset_id", opt(r.gain_set_id)},
          {"model_id", opt(r.model_id)},
          {"parent_run_id", opt(r.parent_run_id)},
          {"software_version", r.software_version},
          {"config", r.config},
          {"metrics", r.metrics},
          {"channels", channels},
          {"sample_rate_hz", r.sample_rate_hz},
          {"sample_count", r.sample_count},
          {"chunk_count", r.chunk_count},
          {"record_mode", r.record_mode},
          {"samples", r.samples},
          {"pinned", r.pinned},
          {"sample_bytes", r.sample_bytes},
          {"storage", r.storage}};
}

void register_run_routes(http::Router& router, AppContext& ctx) {
  router.add({"GET", "/api/runs", http::Access::viewer, http::Execution::read,
              [&ctx](ApiRequest& r) {
                http::reject_unknown_query(r, {"kind", "status", "page_size", "page_token"});
                db::RunQuery q;
                if (auto k = r.query_param("kind")) {
                  if (!in_list(*k, db::kRunKinds)) throw ApiError(422, "query parameter 'kind' = '" + *k + "' is not a run kind", "kind");
                  q.kind = *k;
                }
                if (auto s = r.query_param("status")) {
                  if (!in_list(*s, db::kRunStatuses)) throw ApiError(422, "query parameter 'status' = '" + *s + "' is not a run status", "status");
                  q.status = *s;
                }
                if (auto ps = r.query_param("page_size")) q.page_size = static_cast<int>(http::parse_query_int("page_size", *ps, 1, db::kMaxPageSize));
                if (auto pt = r.query_param("page_token")) q.page_token = *pt;
                db::RunPage page;
                try {
                  page = ctx.store->list_runs(q);
                } catch (const db::InvalidArgument& e) {
                  throw ApiError(400, e.what(), "page_token");
                }
                json runs = json::array();
                for (const auto& run : page.runs) {
                  json j = run_json(run);
                  j.erase("config");
                  runs.push_back(std::move(j));
                }
                return ApiResponse::json(200, json{{"runs", runs}, {"next_page_token", page.next_page_token}}.dump());
              },
              {"Runs, newest first; filter by kind and status; cursor pagination (page_size ≤ 1000, page_token).", "",
               {"kind", "status", "page_size", "page_token"}, {400, 422}}});

  router.add({"GET", "/api/runs/{id}", http::Access::viewer, http::Execution::io_thread,
              [&ctx](ApiRequest& r) { return ApiResponse::json(200, run_json(ctx.store->get_run(http::parse_path_id(r, "id"))).dump()); },
              {"Run metadata, config snapshot and metrics.", "", {}, {404}}});

  router.add({"GET", "/api/runs/{id}/samples", http::Access::viewer, http::Execution::read,
              [&ctx](ApiRequest& r) {
                http::reject_unknown_query(r, {"channels", "from", "to", "max_points"});
                const auto id = http::parse_path_id(r, "id");
                const auto run = ctx.store->get_run(id);
                db::SampleQuery q;
                parse_sample_range(r, run, q);
                if (auto m = r.query_param("max_points")) q.max_points = static_cast<int>(http::parse_query_int("max_points", *m, 2, 100000));
                auto s = ctx.store->read_samples(id, q);
                json names = json::array();
                for (const auto& c : s.channels) names.push_back({{"name", c.name}, {"unit", c.unit}});
                json head = {{"run_id", id}, {"channels", names}, {"decimated", s.decimated},
                             {"sample_rate_hz", s.sample_rate_hz}, {"source", s.source},
                             {"resolution_s", s.resolution_ns * 1e-9}, {"samples_in_range", s.samples_in_range},
                             {"from_s", (s.from_ns - run.started_ns) * 1e-9}, {"to_s", (s.to_ns - run.started_ns) * 1e-9}};
                ApiResponse res;
                res.status = 200;
                res.stream = std::make_shared<SamplesJsonBody>(std::move(head), std::move(s), run.started_ns);
                return res;
              },
              {"Samples of chosen channels in [from, to] (s since run start); min/max decimated to max_points per channel.",
               "", {"channels", "from", "to", "max_points"}, {400, 404, 422}}});

  // Deleting an ended run's samples frees the bulk of the database (a full identification records
  // ~0.8 GB) and keeps what was learned: the run, its metrics, FRF and events. One SQL DELETE of
  // its chunks: quick enough for the I/O thread only for small runs, so it runs on the job pool.
  router.add({"DELETE", "/api/runs/{id}/samples", http::Access::operator_role, http::Execution::job,
              [&ctx](ApiRequest& r) {
                http::reject_unknown_query(r, {});
                const auto id = http::parse_path_id(r, "id");
                const auto before = ctx.store->get_run(id);
                if (before.status == "running")
                  throw ApiError(409, "run " + std::to_string(id) + " is still recording: end it (land) first", "id");
                const std::int64_t removed = ctx.store->delete_samples(id, r.principal->name);
                ctx.log_event("run", r.principal->name,
                              {{"action", "samples_deleted"}, {"samples", removed}, {"chunks", before.chunk_count}}, id);
                return ApiResponse::json(200, json{{"run_id", id},
                                                   {"samples_deleted", removed},
                                                   {"chunks_deleted", before.chunk_count},
                                                   {"run", run_json(ctx.store->get_run(id))}}
                                                  .dump());
              },
              {"Delete an ended run's stored samples to free space; the run, its metrics (which record the "
               "deletion under samples_deleted), FRF points and events stay. 409 while it records.",
               "", {}, {404, 409}}});

  // Runs on the read pool: it checks the run and channels (400/404/422 before any byte is sent) and,
  // for .mat, reads and writes the file; CSV rows are read chunk by chunk on the body thread as the
  // client takes them (chunked body).
  router.add({"GET", "/api/runs/{id}/export", http::Access::viewer, http::Execution::read,
              [&ctx](ApiRequest& r) {
                http::reject_unknown_query(r, {"format", "channels", "from", "to"});
                const auto id = http::parse_path_id(r, "id");
                const auto format = r.query_param("format").value_or("csv");
                if (format == "mat") return samples_mat_response(ctx, r, id);
                if (format != "csv") throw ApiError(422, "query parameter 'format' must be csv or mat (got '" + format + "')", "format");
                if (r.query_param("from") || r.query_param("to"))
                  throw ApiError(400, "query parameters 'from'/'to' are for format=mat; the CSV export is the whole run", r.query_param("from") ? "from" : "to");
                std::vector<std::string> channels;
                if (auto c = r.query_param("channels")) channels = split_channels(*c);
                ApiResponse res;
                res.status = 200;
                res.content_type = "text/csv; charset=utf-8";
                try {
                  res.stream = std::make_shared<CsvBody>(*ctx.store, id, channels);
                } catch (const db::InvalidArgument& e) {
                  throw ApiError(422, e.what(), "channels");
                } catch (const db::Conflict& e) {
                  throw ApiError(409, e.what(), "id");  // no full-rate samples: the message says why
                }
                res.headers.emplace_back("Content-Disposition", "attachment; filename=\"run-" + std::to_string(id) + ".csv\"");
                return res;
              },
              {"Export of a run's samples: CSV (default), streamed chunk by chunk, the whole run; or format=mat "
               "(MATLAB level 5: t_s, sample_rate_hz, one single column per channel) of [from, to] s since the run start, "
               "at most 500000 samples per channel.", "",
               {"format", "channels", "from", "to"}, {400, 404, 422}}});
}

}  // namespace server::api
