// The commissioning report as one self-contained HTML document, rendered from its JSON
// (report_service.cpp) and nothing else: every figure printed is the JSON number's own text.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "server/app/report_service.hpp"

namespace server::app {

using nlohmann::json;

namespace report_html_detail {

std::string esc(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

/// A value as text: strings as they are, everything else as its JSON text (numbers exactly as the
/// JSON answer writes them).
std::string text(const json& v) {
  if (v.is_string()) return esc(v.get<std::string>());
  if (v.is_null()) return "—";
  return esc(v.dump());
}

std::string pass_text(const json& v) {
  if (v.is_boolean()) return v.get<bool>() ? "<span class=\"pass\">pass</span>" : "<span class=\"fail\">fail</span>";
  return "<span class=\"none\">no verdict</span>";
}

/// Every scalar leaf of `v` as a row "path | value".
void flatten(const json& v, const std::string& path, std::ostringstream& out) {
  if (v.is_object()) {
    for (const auto& [k, item] : v.items()) flatten(item, path.empty() ? k : path + "." + k, out);
  } else if (v.is_array()) {
    for (std::size_t i = 0; i < v.size(); ++i) flatten(v[i], path + "[" + std::to_string(i) + "]", out);
  } else {
    out << "<tr><td class=\"key\">" << esc(path) << "</td><td>" << text(v) << "</td></tr>\n";
  }
}

void missing_block(const json& section, std::ostringstream& out) {
  out << "<p class=\"missing\">Missing: " << text(section.value("reason", json("no record"))) << "</p>\n";
}

/// The z-plane: unit circle, closed-loop poles (×) and observer poles (○), as stored.
void pole_plot(const json& cl, const json& obs, std::ostringstream& out) {
  double r = 1.0;
  for (const json* list : {&cl, &obs})
    if (list->is_array())
      for (const auto& p : *list)
        if (p.contains("re") && p.contains("im")) r = std::max(r, std::hypot(p["re"].get<double>(), p["im"].get<double>()));
  r *= 1.1;
  const double size = 240.0, half = size / 2.0, scale = half / r;
  out << "<svg class=\"plot\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" << size << "\" height=\"" << size
      << "\" viewBox=\"0 0 " << size << ' ' << size << "\" role=\"img\" aria-label=\"z-plane poles\">\n"
      << "<line x1=\"0\" y1=\"" << half << "\" x2=\"" << size << "\" y2=\"" << half << "\" class=\"axis\"/>"
      << "<line x1=\"" << half << "\" y1=\"0\" x2=\"" << half << "\" y2=\"" << size << "\" class=\"axis\"/>\n"
      << "<circle cx=\"" << half << "\" cy=\"" << half << "\" r=\"" << scale << "\" class=\"unit\"/>\n";
  if (cl.is_array())
    for (const auto& p : cl) {
      if (!p.contains("re")) continue;
      const double x = half + p["re"].get<double>() * scale, y = half - p["im"].get<double>() * scale;
      out << "<path d=\"M" << x - 3 << ' ' << y - 3 << "L" << x + 3 << ' ' << y + 3 << "M" << x - 3 << ' ' << y + 3 << "L" << x + 3
          << ' ' << y - 3 << "\" class=\"cl\"/>";
    }
  if (obs.is_array())
    for (const auto& p : obs) {
      if (!p.contains("re")) continue;
      out << "<circle cx=\"" << half + p["re"].get<double>() * scale << "\" cy=\"" << half - p["im"].get<double>() * scale
          << "\" r=\"3\" class=\"obs\"/>";
    }
  out << "\n<text x=\"4\" y=\"12\">z-plane, unit circle; × closed loop, ○ observer</text></svg>\n";
}

/// |G_ii| in dB over log frequency for the four radial outputs, the model's dashed; as stored.
void frf_plot(const json& frf, std::ostringstream& out) {
  const json& f = frf["frequency_hz"];
  double fmin = 1e300, fmax = 0.0, lo = 1e300, hi = -1e300;
  for (std::size_t k = 0; k < f.size(); ++k) {
    fmin = std::min(fmin, f[k].get<double>());
    fmax = std::max(fmax, f[k].get<double>());
    for (const char* key : {"G_magnitude_db", "G_model_magnitude_db"})
      for (const auto& v : frf[key][k])
        if (v.is_number()) {
          lo = std::min(lo, v.get<double>());
          hi = std::max(hi, v.get<double>());
        }
  }
  if (!(fmin > 0.0) || !(hi > lo)) return;
  if (fmax <= fmin) fmax = fmin * 10.0;
  const double w = 480.0, h = 220.0, pad = 30.0;
  auto x = [&](double hz) { return pad + (std::log10(hz) - std::log10(fmin)) / (std::log10(fmax) - std::log10(fmin)) * (w - 2 * pad); };
  auto y = [&](double db) { return h - pad - (db - lo) / (hi - lo) * (h - 2 * pad); };
  static const char* kColours[4] = {"#a00", "#06c", "#080", "#a60"};
  out << "<svg class=\"plot\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h << "\" viewBox=\"0 0 " << w
      << ' ' << h << "\" role=\"img\" aria-label=\"FRF magnitude\">\n";
  for (const char* key : {"G_magnitude_db", "G_model_magnitude_db"})
    for (std::size_t i = 0; i < 4; ++i) {
      std::ostringstream d;
      bool first = true;
      for (std::size_t k = 0; k < f.size(); ++k) {
        const json& v = frf[key][k][i];
        if (!v.is_number()) continue;
        d << (first ? "M" : "L") << x(f[k].get<double>()) << ' ' << y(v.get<double>());
        first = false;
      }
      if (first) continue;
      out << "<path d=\"" << d.str() << "\" fill=\"none\" stroke=\"" << kColours[i] << "\""
          << (std::string(key) == "G_model_magnitude_db" ? " stroke-dasharray=\"4 3\"" : "") << "/>\n";
    }
  out << "</svg>\n<p class=\"caption\">|G_ii| in dB over log frequency (" << text(f.front()) << "–" << text(f.back())
      << " Hz, " << text(json(lo)) << " to " << text(json(hi)) << " dB); solid measured, dashed model; x_D red, y_D blue, x_ND green, y_ND orange.</p>\n";
}

/// Rotor positions in µm over time (the store's min/max buckets drawn as two lines), as stored.
void trace_plot(const json& tr, std::ostringstream& out) {
  const json& t = tr["t_s"];
  if (t.size() < 2) return;
  const bool dec = tr.value("decimated", false);
  double lo = 1e300, hi = -1e300;
  for (const char* key : {"values", "min", "max"})
    if (tr.contains(key))
      for (const auto& row : tr[key])
        for (const auto& v : row) {
          lo = std::min(lo, v.get<double>());
          hi = std::max(hi, v.get<double>());
        }
  if (!(hi > lo)) return;
  const double t0 = t.front().get<double>(), t1 = t.back().get<double>();
  const double w = 480.0, h = 200.0, pad = 20.0;
  auto x = [&](double s) { return pad + (s - t0) / (t1 - t0) * (w - 2 * pad); };
  auto y = [&](double m) { return h - pad - (m - lo) / (hi - lo) * (h - 2 * pad); };
  static const char* kColours[4] = {"#a00", "#06c", "#080", "#a60"};
  out << "<svg class=\"plot\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h << "\" viewBox=\"0 0 " << w
      << ' ' << h << "\" role=\"img\" aria-label=\"rotor positions\">\n";
  if (lo < 0.0 && hi > 0.0) out << "<line x1=\"" << pad << "\" y1=\"" << y(0.0) << "\" x2=\"" << w - pad << "\" y2=\"" << y(0.0) << "\" class=\"axis\"/>\n";
  const std::vector<std::string> keys = dec ? std::vector<std::string>{"min", "max"} : std::vector<std::string>{"values"};
  for (const auto& key : keys)
    for (std::size_t c = 0; c < tr[key].size() && c < 4; ++c) {
      std::ostringstream d;
      const json& row = tr[key][c];
      for (std::size_t k = 0; k < row.size() && k < t.size(); ++k) d << (k ? "L" : "M") << x(t[k].get<double>()) << ' ' << y(row[k].get<double>());
      out << "<path d=\"" << d.str() << "\" fill=\"none\" stroke-width=\"0.8\" stroke=\"" << kColours[c] << "\"/>\n";
    }
  out << "</svg>\n<p class=\"caption\">Rotor positions ";
  for (std::size_t c = 0; c < tr["channels"].size(); ++c) out << (c ? ", " : "") << text(tr["channels"][c]);
  out << " (red, blue, green, orange) over " << text(t.front()) << "–" << text(t.back()) << " s after the run's start, "
      << text(json(lo)) << " to " << text(json(hi)) << " m; " << (dec ? "min and max of each of the store's buckets" : "every sample")
      << " (" << text(tr["source"]) << ").</p>\n";
}

void pole_table(const char* title, const json& poles, std::ostringstream& out) {
  out << "<h4>" << title << "</h4>\n";
  if (!poles.is_array() || poles.empty()) {
    out << "<p class=\"missing\">Missing: none stored</p>\n";
    return;
  }
  out << "<table class=\"poles\"><tr><th>#</th><th>re</th><th>im</th></tr>\n";
  for (std::size_t i = 0; i < poles.size(); ++i)
    out << "<tr><td>" << i + 1 << "</td><td>" << text(poles[i].value("re", json(nullptr))) << "</td><td>"
        << text(poles[i].value("im", json(nullptr))) << "</td></tr>\n";
  out << "</table>\n";
}

/// One row per machine parameter: a {"value", "unit"} leaf or a bare value; a group's members are
/// named "group.member", as the provenance names them.
void parameter_rows(const json& group, const json& provenance, const std::string& prefix, std::ostringstream& out) {
  for (const auto& [key, v] : group.items()) {
    const std::string name = prefix.empty() ? key : prefix + "." + key;
    if (name == "description") continue;
    if (v.is_object() && !v.contains("value")) {
      parameter_rows(v, provenance, name, out);
      continue;
    }
    const json prov = provenance.is_object() && provenance.contains(name) ? provenance[name] : json(nullptr);
    const json value = v.is_object() ? v["value"] : v;
    const json unit = v.is_object() ? v.value("unit", json("")) : json("");
    const json source = prov.is_object() ? prov.value("source", json(nullptr)) : prov;
    const json note = prov.is_object() ? prov.value("note", json("")) : json("");
    out << "<tr><td class=\"key\">" << esc(name) << "</td><td>" << text(value) << "</td><td>" << text(unit) << "</td><td>"
        << text(source) << "</td><td>" << text(note) << "</td></tr>\n";
  }
}

void model_html(const json& m, std::ostringstream& out) {
  out << "<section id=\"model\"><h2>Machine and model</h2>\n";
  if (m.value("missing", true)) {
    missing_block(m, out);
    out << "</section>\n";
    return;
  }
  out << "<p>Model " << text(m["id"]) << ": lineage " << text(m["name"]) << ", version " << text(m["version"])
      << ", created " << text(m["created"]) << ".</p>\n<p>Lineage: ";
  bool first = true;
  for (const auto& l : m["lineage"]) {
    out << (first ? "" : " → ") << "model " << text(l["id"]) << " (" << text(l["name"]) << " v" << text(l["version"]) << ", "
        << text(l["created"]) << ")";
    first = false;
  }
  out << "</p>\n<table class=\"parameters\"><tr><th>parameter</th><th>value</th><th>unit</th><th>source</th><th>note</th></tr>\n";
  parameter_rows(m["parameters"], m["provenance"], "", out);
  out << "</table></section>\n";
}

void gain_set_html(const json& g, std::ostringstream& out) {
  out << "<section id=\"gain_set\"><h2>Design: gain set</h2>\n";
  if (g.value("missing", true)) {
    missing_block(g, out);
    out << "</section>\n";
    return;
  }
  out << "<p>Gain set " << text(g["id"]) << " (" << text(g["name"]) << " v" << text(g["version"]) << "), method "
      << text(g["method"]) << ", designed on model " << text(g["model_id"]) << ", created " << text(g["created"])
      << "; stable: " << text(g["stable"]) << "; active: " << text(g["active"]) << ".</p>\n";
  out << "<h3>Inputs (weights or poles)</h3><table>\n";
  flatten(g["inputs"], "", out);
  out << "</table>\n<h3>Verdict (spectral radii, residuals)</h3><table>\n";
  flatten(g["verdict"], "", out);
  out << "</table>\n<h3>Axial PID</h3>";
  if (g["axial"].is_null()) {
    out << "<p class=\"missing\">Missing: none stored</p>\n";
  } else {
    out << "<table>\n";
    flatten(g["axial"], "", out);
    out << "</table>\n";
  }
  out << "<h3>Poles</h3>\n";
  pole_plot(g["closed_loop_poles"], g["observer_poles"], out);
  pole_table("Closed-loop poles", g["closed_loop_poles"], out);
  pole_table("Observer poles", g["observer_poles"], out);
  out << "<h3>Activations</h3>";
  if (g["activations"].empty()) {
    out << "<p class=\"missing\">Missing: this gain set was never activated</p>\n";
  } else {
    out << "<table><tr><th>time</th><th>actor</th><th>reason</th></tr>\n";
    for (const auto& a : g["activations"])
      out << "<tr><td>" << text(a["activated"]) << "</td><td>" << text(a["actor"]) << "</td><td>" << text(a["reason"]) << "</td></tr>\n";
    out << "</table>\n";
  }
  out << "</section>\n";
}

void requirements_html(const json& req, std::ostringstream& out) {
  if (!req.is_object()) return;
  out << "<table><tr><th>requirement</th><th>limit</th><th>unit</th><th>D</th><th>ND</th><th>verdict</th><th>source</th></tr>\n";
  for (const auto& [name, row] : req.items()) {
    out << "<tr><td class=\"key\">" << esc(name) << "</td><td>" << text(row.value("limit", json(nullptr))) << "</td><td>"
        << text(row.value("unit", json(""))) << "</td>";
    if (row.contains("ends") && row["ends"].is_array() && row["ends"].size() == 2) {
      for (const auto& e : row["ends"]) out << "<td>" << text(e.value("value", json(nullptr))) << "</td>";
    } else {
      out << "<td colspan=\"2\">" << text(row.value("value", json(nullptr))) << "</td>";
    }
    out << "<td>" << pass_text(row.value("pass", json(nullptr))) << "</td><td>" << text(row.value("source", json(nullptr)))
        << "</td></tr>\n";
  }
  out << "</table>\n";
}

void run_html(const std::string& kind, const json& s, std::ostringstream& out) {
  out << "<section id=\"run-" << esc(kind) << "\"><h2>" << text(s.value("title", json(kind))) << "</h2>\n";
  if (s.value("missing", true)) {
    missing_block(s, out);
    out << "</section>\n";
    return;
  }
  const json& r = s["run"];
  out << "<p>Run " << text(r["id"]) << " (" << text(r["kind"]) << ", " << text(s["selected"]) << "): " << text(r["status"]);
  if (r["status_detail"].is_string() && !r["status_detail"].get<std::string>().empty()) out << " — " << text(r["status_detail"]);
  out << "; started " << text(r["started"]) << ", ended " << text(r["ended"]) << "; gain set " << text(r["gainset_id"])
      << ", model " << text(r["model_id"]) << ", software " << text(r["software_version"]) << ".</p>\n";
  const json& v = s["verdict"];
  out << "<p>Verdict: " << pass_text(v["pass"]);
  if (v.contains("reason")) out << " (" << text(v["reason"]) << ")";
  out << "</p>\n";
  requirements_html(v["requirements"], out);
  if (s.contains("traces")) {
    out << "<h3>Rotor positions</h3>\n";
    if (s["traces"].value("missing", true)) missing_block(s["traces"], out);
    else trace_plot(s["traces"], out);
  }
  if (s.contains("frf")) {
    out << "<h3>FRF magnitude (diagonal)</h3>\n";
    if (s["frf"].value("missing", true)) missing_block(s["frf"], out);
    else frf_plot(s["frf"], out);
  }
  out << "<h3>Stored metrics</h3><table class=\"metrics\">\n";
  flatten(s["metrics"], "", out);
  out << "</table></section>\n";
}

void events_html(const json& e, std::ostringstream& out) {
  out << "<section id=\"events\"><h2>Events of the campaign</h2>\n<p>Kinds ";
  for (std::size_t i = 0; i < e["kinds"].size(); ++i) out << (i ? ", " : "") << text(e["kinds"][i]);
  out << " since " << text(e["since"]) << (e.value("truncated", false) ? " (truncated: the newest of each kind are listed)" : "")
      << ".</p>\n";
  if (e["items"].empty()) {
    out << "<p>None.</p></section>\n";
    return;
  }
  out << "<table><tr><th>time</th><th>kind</th><th>actor</th><th>run</th><th>details</th></tr>\n";
  for (const auto& i : e["items"])
    out << "<tr><td>" << text(i["time"]) << "</td><td>" << text(i["kind"]) << "</td><td>" << text(i["actor"]) << "</td><td>"
        << text(i["run_id"]) << "</td><td class=\"details\">" << text(i["details"]) << "</td></tr>\n";
  out << "</table></section>\n";
}

void software_html(const json& s, std::ostringstream& out) {
  out << "<section id=\"software\"><h2>Software and configuration</h2>\n<p>bc-server " << text(s["version"]) << ".</p>\n";
  if (s["config_files"].empty()) {
    out << "<p class=\"missing\">Missing: the server recorded no configuration file</p></section>\n";
    return;
  }
  out << "<table><tr><th>role</th><th>file</th><th>bytes</th><th>SHA-256</th></tr>\n";
  for (const auto& f : s["config_files"])
    out << "<tr><td>" << text(f["role"]) << "</td><td>" << text(f["path"]) << "</td><td>" << text(f["bytes"])
        << "</td><td class=\"hash\">" << text(f["sha256"]) << "</td></tr>\n";
  out << "</table></section>\n";
}

constexpr const char* kStyle = R"(
@page { size: A4; margin: 15mm 12mm; }
body { font: 10pt/1.35 system-ui, sans-serif; color: #111; max-width: 190mm; margin: 0 auto; }
h1 { font-size: 16pt; margin: 0 0 4pt; } h2 { font-size: 13pt; border-bottom: 1px solid #888; margin-top: 14pt; }
h3 { font-size: 11pt; margin: 8pt 0 3pt; } h4 { font-size: 10pt; margin: 6pt 0 2pt; }
table { border-collapse: collapse; width: 100%; margin: 3pt 0; font-size: 8.5pt; }
th, td { border: 1px solid #bbb; padding: 1pt 4pt; text-align: left; vertical-align: top; }
tr { break-inside: avoid; } section { break-inside: auto; }
td.key { font-family: ui-monospace, monospace; word-break: break-all; }
td { overflow-wrap: anywhere; } td.hash, td.details { font-family: ui-monospace, monospace; word-break: break-all; }
.pass { color: #064; font-weight: bold; } .fail { color: #a00; font-weight: bold; } .none { color: #555; }
.missing { color: #a00; font-style: italic; } .caption { font-size: 8pt; color: #333; margin: 1pt 0 4pt; }
svg.plot { border: 1px solid #bbb; font-size: 8px; } svg .axis { stroke: #ccc; } svg .unit { fill: none; stroke: #444; }
svg .cl { stroke: #a00; stroke-width: 1.2; } svg .obs { fill: none; stroke: #06c; }
table.poles { width: auto; display: inline-table; margin-right: 8pt; }
)";

}  // namespace report_html_detail

std::string commissioning_report_html(const json& report) {
  using namespace report_html_detail;
  std::ostringstream out;
  out << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>Commissioning report</title>\n<style>"
      << kStyle << "</style></head><body>\n<h1>Commissioning report</h1>\n";
  const json& m = report["model"];
  out << "<p>Machine model " << (m.value("missing", true) ? std::string("missing") : text(m["id"])) << ", gain set "
      << (report["gain_set"].value("missing", true) ? std::string("missing") : text(report["gain_set"]["id"]))
      << "; bc-server " << text(report["software"]["version"]) << ".</p>\n";
  out << "<p class=\"generated\">Generated " << text(report["generated"]) << "</p>\n";
  model_html(m, out);
  gain_set_html(report["gain_set"], out);
  for (const char* kind : kReportRunKinds) run_html(kind, report["runs"][kind], out);
  events_html(report["events"], out);
  software_html(report["software"], out);
  out << "</body></html>\n";
  return out.str();
}

}  // namespace server::app
