// The commissioning report's content, from stored records only (docs/report.md).
#include "server/app/report_service.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <set>

#include <openssl/evp.h>

#include "db/errors.hpp"
#include "db/store.hpp"
#include "server/app/errors.hpp"
#include "server/app/gainset_service.hpp"
#include "server/app/model_service.hpp"

namespace server::app {

using nlohmann::json;

namespace report_detail {

/// Events of the campaign the report lists, and how many of each at most.
constexpr const char* kReportEventKinds[] = {"model", "gain_set", "trip", "touchdown", "error", "recovery"};
constexpr std::size_t kReportEventsPerKind = 500;

const char* section_title(const std::string& kind) {
  if (kind == "liftup_sim") return "Simulated lift-up (step IV)";
  if (kind == "liftup") return "Lift-up on the rig (step V)";
  if (kind == "identification") return "Identification (step VI)";
  return "Rotation";
}

json missing(const std::string& reason) { return {{"missing", true}, {"reason", reason}}; }

json opt_id(const std::optional<std::int64_t>& v) { return v ? json(*v) : json(nullptr); }

std::string sha256_hex(const std::string& bytes) {
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int length = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), digest.data(), &length, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("SHA-256 failed");
  std::string out;
  char hex[3];
  for (unsigned int i = 0; i < length; ++i) {
    std::snprintf(hex, sizeof hex, "%02x", digest[i]);
    out += hex;
  }
  return out;
}

json model_section(const AppContext& ctx, const ReportSelection& selection, std::int64_t& campaign_since_ns) {
  db::ModelRecord record;
  if (selection.model_id) {
    try {
      record = ctx.store->get_model(*selection.model_id);
    } catch (const db::NotFound&) {
      throw NotFound("no model with id " + std::to_string(*selection.model_id), "model_id");
    }
  } else {
    try {
      record = current_model(ctx).record;
    } catch (const Unavailable& e) {
      return missing(e.what());
    }
  }
  // Lineage: from the oldest ancestor to this version.
  json lineage = json::array();
  std::vector<db::ModelRecord> chain{record};
  std::set<std::int64_t> seen{record.id};
  while (chain.back().parent_id && !seen.contains(*chain.back().parent_id)) {
    seen.insert(*chain.back().parent_id);
    chain.push_back(ctx.store->get_model(*chain.back().parent_id));
  }
  for (auto it = chain.rbegin(); it != chain.rend(); ++it)
    lineage.push_back({{"id", it->id}, {"name", it->name}, {"version", it->version}, {"created", iso_time(it->created_ns)},
                       {"created_ns", it->created_ns}});
  campaign_since_ns = chain.back().created_ns;
  return {{"missing", false},
          {"id", record.id},
          {"name", record.name},
          {"version", record.version},
          {"parent_id", opt_id(record.parent_id)},
          {"created", iso_time(record.created_ns)},
          {"created_ns", record.created_ns},
          {"parameters", record.parameters},
          {"provenance", record.provenance},
          {"lineage", lineage}};
}

json gain_set_section(const AppContext& ctx, const ReportSelection& selection) {
  db::GainSetRecord record;
  if (selection.gainset_id) {
    try {
      record = ctx.store->get_gain_set(*selection.gainset_id);
    } catch (const db::NotFound&) {
      throw NotFound("no gain set with id " + std::to_string(*selection.gainset_id), "gainset_id");
    }
  } else {
    auto active = ctx.store->active_gain_set();
    if (!active) return missing("no gain set is active");
    record = *active;
  }
  json out = gain_set_json(record, false);
  out["missing"] = false;
  out["created_ns"] = record.created_ns;
  out["axial"] = record.matrices.contains("axial") ? record.matrices["axial"] : json(nullptr);
  out["sample_time_s"] = record.matrices.contains("sample_time_s") ? record.matrices["sample_time_s"] : json(nullptr);
  json activations = json::array();
  for (const auto& a : ctx.store->activation_history())
    if (a.gain_set_id == record.id)
      activations.push_back({{"id", a.id}, {"activated", iso_time(a.activated_ns)}, {"activated_ns", a.activated_ns},
                             {"actor", a.actor}, {"reason", a.reason}});
  std::reverse(activations.begin(), activations.end());  // oldest first
  out["activations"] = activations;
  return out;
}

/// The stored verdict of a run: where in its metrics the server keeps pass/fail, if it does.
json run_verdict(const db::RunRecord& run) {
  const json& m = run.metrics;
  const json* holder = nullptr;
  std::string source;
  if (run.kind == "liftup_sim" && m.is_object() && m.contains("pass")) {
    holder = &m;
    source = "metrics";
  } else if (run.kind == "liftup" && m.is_object() && m.contains("liftup") && m["liftup"].contains("pass")) {
    holder = &m["liftup"];
    source = "metrics.liftup";
  }
  if (!holder) {
    const std::string why = run.kind == "liftup" ? "the run's metrics hold no lift-up evaluation"
                                                 : "the server states no pass/fail requirement for " + run.kind + " runs";
    return {{"pass", nullptr}, {"reason", why}, {"requirements", nullptr}, {"failures", nullptr}, {"source", nullptr}};
  }
  return {{"pass", (*holder)["pass"]},
          {"requirements", holder->value("requirements", json(nullptr))},
          {"failures", holder->value("failures", json(nullptr))},
          {"source", source}};
}

json run_section(const db::RunRecord& run, bool selected) {
  return {{"missing", false},
          {"title", section_title(run.kind)},
          {"selected", selected ? "runs" : "latest"},
          {"run",
           {{"id", run.id},
            {"kind", run.kind},
            {"status", run.status},
            {"status_detail", run.status_detail},
            {"started", iso_time(run.started_ns)},
            {"started_ns", run.started_ns},
            {"ended", run.ended_ns ? json(iso_time(*run.ended_ns)) : json(nullptr)},
            {"ended_ns", opt_id(run.ended_ns)},
            {"gainset_id", opt_id(run.gain_set_id)},
            {"model_id", opt_id(run.model_id)},
            {"software_version", run.software_version}}},
          {"metrics", run.metrics},
          {"verdict", run_verdict(run)}};
}

/// The diagonal of the stored radial FRF (G_ii, the model's, coherence) per frequency, as stored.
json frf_diagonal(const AppContext& ctx, std::int64_t run_id) {
  json f = json::array(), g = json::array(), model = json::array(), coherence = json::array();
  for (const auto& row : ctx.store->list_frf_points(run_id)) {
    const json& b = row.response.is_object() && row.response.contains("radial") ? row.response["radial"] : json(nullptr);
    if (!b.is_object() || !b.contains("G_magnitude_db")) continue;
    json gi = json::array(), mi = json::array(), ci = json::array();
    for (std::size_t i = 0; i < 4; ++i) {
      gi.push_back(b["G_magnitude_db"][i][i]);
      mi.push_back(b.contains("G_model_magnitude_db") ? b["G_model_magnitude_db"][i][i] : json(nullptr));
      ci.push_back(b.contains("coherence") ? b["coherence"][i][i] : json(nullptr));
    }
    f.push_back(row.frequency_hz);
    g.push_back(gi);
    model.push_back(mi);
    coherence.push_back(ci);
  }
  if (f.empty()) return missing("the run stored no radial FRF");
  return {{"missing", false}, {"outputs", json::array({"x_D", "y_D", "x_ND", "y_ND"})}, {"frequency_hz", f},
          {"G_magnitude_db", g}, {"G_model_magnitude_db", model}, {"coherence", coherence}};
}

/// Points per channel of a lift-up run's position traces in the report (min/max decimated by the store).
constexpr int kReportTracePoints = 400;

/// The rotor positions of a lift-up run as the store answers GET /api/runs/{id}/samples with
/// channels x_d_m,y_d_m,x_nd_m,y_nd_m and max_points 400.
json liftup_traces(const AppContext& ctx, const db::RunRecord& run) {
  db::SampleQuery q;
  for (const char* name : {"x_d_m", "y_d_m", "x_nd_m", "y_nd_m"})
    for (const auto& c : run.channels)
      if (c.name == name) q.channels.push_back(name);
  if (q.channels.empty()) return missing("the run records no rotor position channels");
  if (run.sample_count == 0 && run.samples != "decimated" && run.samples != "summary")
    return missing("the run keeps no samples (samples: " + run.samples + ")");
  q.max_points = kReportTracePoints;
  db::SampleSeries series;
  try {
    series = ctx.store->read_samples(run.id, q);
  } catch (const std::exception& e) {
    return missing(std::string("its samples cannot be read: ") + e.what());
  }
  json t = json::array();
  for (auto ns : series.t_ns) t.push_back(static_cast<double>(ns - run.started_ns) * 1e-9);
  auto rows = [](const std::vector<std::vector<float>>& v) {
    json out = json::array();
    for (const auto& row : v) {
      json r = json::array();
      for (float x : row) r.push_back(static_cast<double>(x));
      out.push_back(std::move(r));
    }
    return out;
  };
  json out = {{"missing", false}, {"channels", q.channels}, {"unit", "m"}, {"max_points", kReportTracePoints},
              {"decimated", series.decimated}, {"source", series.source}, {"t_s", t}};
  if (series.decimated) {
    out["min"] = rows(series.min);
    out["max"] = rows(series.max);
  } else {
    out["values"] = rows(series.values);
  }
  return out;
}

/// A run's section with what its kind adds: position traces (lift-ups), the FRF (identification).
json run_section_for(const AppContext& ctx, const db::RunRecord& run, bool selected) {
  json out = run_section(run, selected);
  if (run.kind == "identification") out["frf"] = frf_diagonal(ctx, run.id);
  if (run.kind == "liftup_sim" || run.kind == "liftup") out["traces"] = liftup_traces(ctx, run);
  return out;
}

json runs_section(const AppContext& ctx, const ReportSelection& selection) {
  std::map<std::string, db::RunRecord> chosen;
  for (auto id : selection.run_ids) {
    db::RunRecord run;
    try {
      run = ctx.store->get_run(id);
    } catch (const db::NotFound&) {
      throw NotFound("query parameter 'runs' names run " + std::to_string(id) + ", which does not exist", "runs");
    }
    if (std::find_if(std::begin(kReportRunKinds), std::end(kReportRunKinds), [&](const char* k) { return run.kind == k; }) ==
        std::end(kReportRunKinds))
      throw FieldError("runs", std::to_string(id),
                       "is a " + run.kind + " run; the report takes liftup_sim, liftup, identification and rotation runs");
    if (chosen.contains(run.kind))
      throw FieldError("runs", std::to_string(id),
                       "is a second " + run.kind + " run (run " + std::to_string(chosen[run.kind].id) + " is one); give at most one per kind");
    chosen[run.kind] = std::move(run);
  }
  json out = json::object();
  for (const char* kind : kReportRunKinds) {
    if (auto it = chosen.find(kind); it != chosen.end()) {
      out[kind] = run_section_for(ctx, it->second, true);
      continue;
    }
    db::RunQuery q;
    q.kind = kind;
    q.page_size = 1;
    const auto page = ctx.store->list_runs(q);
    if (page.runs.empty()) {
      json m = missing(std::string("no ") + kind + " run is stored");
      m["title"] = section_title(kind);
      out[kind] = m;
    } else {
      out[kind] = run_section_for(ctx, page.runs.front(), false);
    }
  }
  return out;
}

json events_section(const AppContext& ctx, std::int64_t since_ns) {
  std::vector<db::EventRecord> all;
  bool truncated = false;
  for (const char* kind : kReportEventKinds) {
    db::EventQuery q;
    q.kind = kind;
    q.page_size = 200;
    std::size_t taken = 0;
    bool older = false;
    while (!older) {
      const auto page = ctx.store->list_events(q);
      for (const auto& e : page.events) {
        if (e.t_ns < since_ns) {
          older = true;
          break;
        }
        if (taken == kReportEventsPerKind) {
          truncated = true;
          older = true;
          break;
        }
        all.push_back(e);
        ++taken;
      }
      if (page.next_page_token.empty()) break;
      q.page_token = page.next_page_token;
    }
  }
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.t_ns != b.t_ns ? a.t_ns < b.t_ns : a.id < b.id; });
  json items = json::array();
  for (const auto& e : all)
    items.push_back({{"id", e.id}, {"time", iso_time(e.t_ns)}, {"t_ns", e.t_ns}, {"kind", e.kind}, {"actor", e.actor},
                     {"run_id", opt_id(e.run_id)}, {"details", e.details}});
  json kinds = json::array();
  for (const char* k : kReportEventKinds) kinds.push_back(k);
  return {{"since", iso_time(since_ns)}, {"since_ns", since_ns}, {"kinds", kinds}, {"items", items},
          {"truncated", truncated}, {"limit_per_kind", kReportEventsPerKind}};
}

}  // namespace report_detail

json commissioning_report(const AppContext& ctx, const ReportSelection& selection, std::int64_t generated_ns) {
  using namespace report_detail;
  std::int64_t since_ns = 0;
  json report = {{"report", "commissioning"}, {"generated", iso_time(generated_ns)}, {"generated_ns", generated_ns}};
  report["selection"] = {{"model_id", opt_id(selection.model_id)},
                         {"gainset_id", opt_id(selection.gainset_id)},
                         {"runs", selection.run_ids}};
  report["model"] = model_section(ctx, selection, since_ns);
  report["gain_set"] = gain_set_section(ctx, selection);
  report["runs"] = runs_section(ctx, selection);
  report["events"] = events_section(ctx, since_ns);
  json files = json::array();
  for (const auto& f : ctx.config_files)
    files.push_back({{"role", f.role}, {"path", f.path}, {"bytes", f.bytes}, {"sha256", f.sha256}});
  report["software"] = {{"version", kSoftwareVersion}, {"config_files", files}};
  return report;
}

bool record_config_file(AppContext& ctx, const std::string& role, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return false;
  ctx.config_files.push_back({role, path, static_cast<std::int64_t>(bytes.size()), report_detail::sha256_hex(bytes)});
  return true;
}

}  // namespace server::app
