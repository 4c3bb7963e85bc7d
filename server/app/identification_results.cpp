#include "server/app/identification_results.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <sstream>

#include "rt/ident/flexible_model.hpp"
#include "rt/ident/iso_zones.hpp"
#include "rt/ident/mode_estimate.hpp"
#include "rt/ident/retune.hpp"
#include "server/app/identification_plan.hpp"

namespace server::app {

using nlohmann::json;
using rt::excite::ExcitationInput;
using rt::ident::Matrix4cd;
using cd = std::complex<double>;

namespace {

/// Sensor j (0..3) of the radial outputs, named as the input at the same place.
const char* radial_output(int j) { return rt::excite::to_string(static_cast<rt::excite::ExcitationInput>(j)); }

json complex_json(cd v) { return json::array({v.real(), v.imag()}); }
cd complex_from(const json& j) { return {j.at(0).get<double>(), j.at(1).get<double>()}; }
double magnitude_db(cd v) { return 20.0 * std::log10(std::max(std::abs(v), 1e-300)); }
double phase_deg(cd v) { return std::arg(v) * 180.0 / std::numbers::pi; }

/// 4×4 of anything, rows = outputs, columns = inputs.
template <typename F>
json matrix4_json(F&& element) {
  json rows = json::array();
  for (int i = 0; i < 4; ++i) {
    json row = json::array();
    for (int j = 0; j < 4; ++j) row.push_back(element(i, j));
    rows.push_back(row);
  }
  return rows;
}
json complex_matrix_json(const Matrix4cd& m) { return matrix4_json([&](int i, int j) { return complex_json(m(i, j)); }); }
json db_matrix_json(const Matrix4cd& m) { return matrix4_json([&](int i, int j) { return magnitude_db(m(i, j)); }); }
json deg_matrix_json(const Matrix4cd& m) { return matrix4_json([&](int i, int j) { return phase_deg(m(i, j)); }); }
Matrix4cd complex_matrix_from(const json& j) {
  Matrix4cd m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = complex_from(j.at(r).at(c));
  return m;
}

bool same_frequency(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(a, b); }

json zone_limits_json(const rt::ident::ZoneLimits& l) { return {{"ab", l.ab}, {"bc", l.bc}, {"cd", l.cd}}; }
std::string zone_text(rt::ident::IsoZone z) { return std::string(1, rt::ident::to_char(z)); }

json radial_block(const rt::ident::FrfPoint& p, const Matrix4cd& model) {
  return {{"G", complex_matrix_json(p.plant)},
          {"G_magnitude_db", db_matrix_json(p.plant)},
          {"G_phase_deg", deg_matrix_json(p.plant)},
          {"S_i", complex_matrix_json(p.input_sensitivity)},
          {"S_i_magnitude_db", db_matrix_json(p.input_sensitivity)},
          {"coherence", matrix4_json([&](int i, int j) { return p.coherence(i, j); })},
          {"relative_std", matrix4_json([&](int i, int j) { return p.relative_std(i, j); })},
          {"condition_u", p.condition_u},
          {"amplitude_a", json::array({p.amplitude_a(0), p.amplitude_a(1), p.amplitude_a(2), p.amplitude_a(3)})},
          {"G_model", complex_matrix_json(model)},
          {"G_model_magnitude_db", db_matrix_json(model)},
          {"G_model_phase_deg", deg_matrix_json(model)}};
}

json axial_block(const rt::ident::AxialFrfPoint& p) {
  return {{"G_z", complex_json(p.plant)},
          {"G_z_magnitude_db", magnitude_db(p.plant)},
          {"G_z_phase_deg", phase_deg(p.plant)},
          {"S_z", complex_json(p.input_sensitivity)},
          {"coherence", p.coherence},
          {"amplitude_a", p.amplitude_a}};
}

json iso14839_3_json(const rt::control::RadialGainSet& gains, const std::vector<rt::ident::FrfPoint>& radial) {
  std::vector<double> f;
  std::vector<Matrix4cd> g;
  for (const auto& p : radial) {
    f.push_back(p.frequency_hz);
    g.push_back(p.plant);
  }
  const auto s = rt::ident::predicted_input_sensitivity(gains, g, f);
  const auto limits = rt::ident::iso14839_3_sensitivity_limits();
  const SensitivityPeaks peaks = sensitivity_peaks(s, f);
  json axes = json::array();
  for (int j = 0; j < 4; ++j)
    axes.push_back({{"axis", radial_output(j)}, {"peak", peaks.peak[j]}, {"peak_hz", peaks.peak_hz[j]},
                    {"zone", zone_text(rt::ident::classify(peaks.peak[j], limits))}});
  const double worst = peaks.worst;
  return {{"quantity", "peak |S_i,jj| per axis: (I - H G)^-1 with H the active gain set's controller and G the measured plant"},
          {"limits", zone_limits_json(limits)},
          {"source", limits.source},
          {"axes", axes},
          {"worst_peak", worst},
          {"zone", zone_text(rt::ident::classify(worst, limits))}};
}

json mode_json(const rt::ident::ModeEstimate& m) {
  return {{"found", m.found}, {"frequency_hz", m.frequency_hz}, {"damping_ratio", m.damping_ratio},
          {"coarse_frequency_hz", m.coarse_frequency_hz}, {"element", m.element},
          {"points_used", m.points_used}, {"note", m.note}};
}

}  // namespace

SensitivityPeaks sensitivity_peaks(const std::vector<Matrix4cd>& s, const std::vector<double>& f) {
  SensitivityPeaks out;
  for (int j = 0; j < 4; ++j) {
    for (std::size_t k = 0; k < s.size() && k < f.size(); ++k)
      if (std::abs(s[k](j, j)) > out.peak[j]) {
        out.peak[j] = std::abs(s[k](j, j));
        out.peak_hz[j] = f[k];
      }
    out.worst = std::max(out.worst, out.peak[j]);
  }
  return out;
}

double snr_db_from_coherence(double g) {
  if (!(g > 0.0)) return -99.0;
  if (g >= 1.0) return 99.0;
  return std::clamp(10.0 * std::log10(g / (1.0 - g)), -99.0, 99.0);
}

json point_json(const rt::excite::PointRecord& r, std::size_t index) {
  using namespace rt::excite;
  const bool axial = r.input == ExcitationInput::axial;
  const int input_channel = ch_i_x_d + static_cast<int>(r.input);  // i_x D … i_z follow the input order
  const cd u = r.lock_in.mean[input_channel];
  json responses = json::array();
  const int first = axial ? ch_z : ch_x_d, last = axial ? ch_z : ch_y_nd;
  for (int c = first; c <= last; ++c) {
    const cd y = r.lock_in.mean[c];
    const cd h = std::abs(u) > 0 ? y / u : cd{0.0, 0.0};
    responses.push_back({{"output", axial ? "z" : radial_output(c)},
                         {"response_m_per_a", complex_json(h)},
                         {"magnitude_db", magnitude_db(h)},
                         {"phase_deg", phase_deg(h)},
                         {"coherence", r.lock_in.coherence[c]},
                         {"snr_db", snr_db_from_coherence(r.lock_in.coherence[c])}});
  }
  return {{"index", index},
          {"input", rt::excite::to_string(r.input)},
          {"point_index", r.point_index},
          {"frequency_hz", r.frequency_hz},
          {"amplitude_a", r.amplitude_a},
          {"adaptations", r.adaptations},
          {"backoffs", r.backoffs},
          {"amplitude_limited", r.amplitude_limited},
          {"peak_displacement_m", r.peak_displacement_m},
          {"peak_current_a", r.peak_current_a},
          {"blocks", r.lock_in.blocks},
          {"responses", responses}};
}

json distortion_json(const rt::excite::DistortionReport& r) {
  static const char* const outputs[4] = {"x_D", "y_D", "x_ND", "y_ND"};
  json channels = json::array();
  for (int c = 0; c < 4; ++c)
    channels.push_back({{"output", outputs[c]},
                        {"odd_db", r.odd_db[c]},
                        {"even_db", r.even_db[c]},
                        {"noise_db", r.noise_db[c]},
                        {"odd_over_noise_db", r.odd_over_noise_db[c]},
                        {"even_over_noise_db", r.even_over_noise_db[c]}});
  return {{"odd_shows", r.odd_shows},
          {"even_shows", r.even_shows},
          {"summary", r.summary},
          {"blocks", r.levels.blocks},
          {"odd_lines", r.levels.odd_lines},
          {"even_lines", r.levels.even_lines},
          {"shows_above_db", 10.0 * std::log10(rt::excite::kDistortionShowsRatio)},
          {"channels", channels}};
}

json iso14839_2_json(const OrbitPeaks& orbit, double min_clearance_m) {
  if (!orbit.measured) return nullptr;
  const auto limits = rt::ident::iso14839_2_displacement_limits(min_clearance_m);
  const auto zd = rt::ident::classify(orbit.drive_end_m, limits), znd = rt::ident::classify(orbit.non_drive_end_m, limits);
  return {{"quantity", limits.quantity},
          {"limits", zone_limits_json(limits)},
          {"source", limits.source},
          {"ends", json::array({{{"end", "D"}, {"peak_m", orbit.drive_end_m}, {"zone", zone_text(zd)}},
                                {{"end", "ND"}, {"peak_m", orbit.non_drive_end_m}, {"zone", zone_text(znd)}}})},
          {"zone", zone_text(std::max(zd, znd))}};
}

IdentificationEvaluation evaluate_identification(const std::vector<rt::excite::PointRecord>& records,
                                                 const rt::model::MachineParameters& machine, int latency_cycles,
                                                 const std::optional<rt::control::RadialGainSet>& active_gains,
                                                 const OrbitPeaks& orbit) {
  IdentificationEvaluation out;
  const rt::ident::FrfEstimate est = rt::ident::estimate_frf(records);
  std::vector<double> f;
  for (const auto& p : est.radial) f.push_back(p.frequency_hz);
  const std::vector<Matrix4cd> model = f.empty() ? std::vector<Matrix4cd>{}
                                                 : rt::ident::design_model_frf(machine, latency_cycles, f);
  // Group records by coherent frequency (one stored row each).
  std::vector<std::pair<double, json>> groups;
  for (std::size_t i = 0; i < records.size(); ++i) {
    auto it = std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return same_frequency(g.first, records[i].frequency_hz); });
    if (it == groups.end()) {
      groups.push_back({records[i].frequency_hz, json::array()});
      it = groups.end() - 1;
    }
    it->second.push_back(point_json(records[i], i));
  }
  for (auto& [freq, points] : groups) {
    db::FrfPoint row;
    row.frequency_hz = freq;
    row.response = {{"records", points}, {"radial", nullptr}, {"axial", nullptr}};
    for (std::size_t k = 0; k < est.radial.size(); ++k)
      if (same_frequency(est.radial[k].frequency_hz, freq)) {
        const auto& p = est.radial[k];
        row.response["radial"] = radial_block(p, model[k]);
        // The store's common form: re/im of the plant G (outputs × inputs) and its coherence.
        row.response["matrix"] = "G";
        row.response["re"] = matrix4_json([&](int i, int j) { return p.plant(i, j).real(); });
        row.response["im"] = matrix4_json([&](int i, int j) { return p.plant(i, j).imag(); });
        row.coherence = matrix4_json([&](int i, int j) { return p.coherence(i, j); });
        row.snr_db = matrix4_json([&](int i, int j) { return snr_db_from_coherence(p.coherence(i, j)); });
      }
    for (const auto& a : est.axial)
      if (same_frequency(a.frequency_hz, freq)) row.response["axial"] = axial_block(a);
    if (row.response["radial"].is_null()) {
      // No complete radial estimate here (axial only, or an aborted run): re/im hold the live
      // responses Y_c/U_j, one column per finished experiment (outputs x_D…y_ND, z in row 0 for
      // the axial input).
      row.response["matrix"] = "live_responses";
      json re = json::array(), im = json::array(), coh = json::array(), snr = json::array();
      for (int c = 0; c < 4; ++c) {
        json r_re = json::array(), r_im = json::array(), r_coh = json::array(), r_snr = json::array();
        for (const auto& point : points) {
          const json& responses = point["responses"];
          const bool has = c < static_cast<int>(responses.size());
          r_re.push_back(has ? responses[c]["response_m_per_a"][0].get<double>() : 0.0);
          r_im.push_back(has ? responses[c]["response_m_per_a"][1].get<double>() : 0.0);
          r_coh.push_back(has ? std::clamp(responses[c]["coherence"].get<double>(), 0.0, 1.0) : 0.0);
          r_snr.push_back(has ? responses[c]["snr_db"].get<double>() : -99.0);
        }
        re.push_back(r_re);
        im.push_back(r_im);
        coh.push_back(r_coh);
        snr.push_back(r_snr);
      }
      row.response["re"] = re;
      row.response["im"] = im;
      row.coherence = coh;
      row.snr_db = snr;
    }
    out.rows.push_back(std::move(row));
  }
  std::sort(out.rows.begin(), out.rows.end(), [](const auto& a, const auto& b) { return a.frequency_hz < b.frequency_hz; });

  json& m = out.metrics;
  m["points"] = records.size();
  m["radial_frequencies"] = est.radial.size();
  m["axial_frequencies"] = est.axial.size();
  m["mode"] = est.radial.empty() ? json(nullptr) : mode_json(rt::ident::estimate_first_mode(est.radial));
  m["iso14839_3"] = active_gains && !est.radial.empty() ? iso14839_3_json(*active_gains, est.radial) : json(nullptr);
  m["iso14839_2"] = iso14839_2_json(orbit, machine.backup_clearance_m);
  return out;
}

json points_from_rows(const std::vector<db::FrfPoint>& rows) {
  json out = json::array();
  for (const auto& r : rows)
    for (const auto& p : r.response.at("records")) out.push_back(p);
  return out;
}

json frf_json_from_rows(const std::vector<db::FrfPoint>& rows) {
  json radial = {{"frequency_hz", json::array()}};
  json axial = {{"frequency_hz", json::array()}};
  for (const auto& r : rows) {
    const json& rb = r.response.at("radial");
    if (!rb.is_null()) {
      radial["frequency_hz"].push_back(r.frequency_hz);
      for (const auto& [key, value] : rb.items()) radial[key].push_back(value);
    }
    const json& ab = r.response.at("axial");
    if (!ab.is_null()) {
      axial["frequency_hz"].push_back(r.frequency_hz);
      for (const auto& [key, value] : ab.items()) axial[key].push_back(value);
    }
  }
  if (radial["frequency_hz"].empty() && axial["frequency_hz"].empty()) return nullptr;
  json out = radial;
  out["axial"] = axial["frequency_hz"].empty() ? json(nullptr) : axial;
  return out;
}

std::string frf_csv(const std::vector<db::FrfPoint>& rows) {
  std::ostringstream csv;
  csv.precision(17);
  csv << "frequency_hz,output,input,G_re,G_im,G_mag_db,G_phase_deg,S_i_re,S_i_im,coherence,relative_std,G_model_re,G_model_im\n";
  for (const auto& r : rows) {
    const json& b = r.response.at("radial");
    if (b.is_null()) continue;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        const cd g = complex_from(b["G"][i][j]), s = complex_from(b["S_i"][i][j]), gm = complex_from(b["G_model"][i][j]);
        csv << r.frequency_hz << ',' << radial_output(i) << ',' << radial_output(j) << ',' << g.real() << ',' << g.imag()
            << ',' << magnitude_db(g) << ',' << phase_deg(g) << ',' << s.real() << ',' << s.imag() << ','
            << b["coherence"][i][j].get<double>() << ',' << b["relative_std"][i][j].get<double>() << ',' << gm.real()
            << ',' << gm.imag() << '\n';
      }
  }
  return csv.str();
}

void frf_points_from_rows(const std::vector<db::FrfPoint>& rows, std::vector<rt::ident::FrfPoint>& frf,
                          std::vector<Matrix4cd>& model) {
  frf.clear();
  model.clear();
  for (const auto& r : rows) {
    const json& b = r.response.at("radial");
    if (b.is_null()) continue;
    rt::ident::FrfPoint p;
    p.frequency_hz = r.frequency_hz;
    p.plant = complex_matrix_from(b["G"]);
    p.input_sensitivity = complex_matrix_from(b["S_i"]);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        p.coherence(i, j) = b["coherence"][i][j].get<double>();
        p.relative_std(i, j) = b["relative_std"][i][j].get<double>();
      }
    for (int j = 0; j < 4; ++j) p.amplitude_a(j) = b["amplitude_a"][j].get<double>();
    p.condition_u = b["condition_u"].get<double>();
    frf.push_back(p);
    model.push_back(complex_matrix_from(b["G_model"]));
  }
}

}  // namespace server::app
