// Lift-up limits with their sources, and the per-metric verdicts of metrics.requirements.
#include "server/app/liftup_requirements.hpp"

#include "rt/control/rig_state.hpp"

namespace server::app {

using nlohmann::json;

namespace {

constexpr const char* kDefaultsSource =
    "default of rt::loop::LiftupRequirements (rt/loop/liftup.hpp, docs/realtime.md); not configurable";
// Mirrors compute_liftup_metrics: measured currents carry noise and quantisation, so a current
// limited exactly at the drive limit passes.
constexpr double kPeakCurrentAllowance = 1.01;

struct MetricRow {
  const char* name;
  const char* unit;
  double rt::loop::EndMetrics::*value;
  double limit;
  std::string source;
  std::string note;
};

}  // namespace

SourcedRequirements liftup_requirements_for(const rt::model::MachineParameters& machine,
                                            std::optional<std::int64_t> model_id) {
  SourcedRequirements r;
  r.limits.max_peak_current_a = machine.drive_current_limit_a;
  r.peak_current_source = "config/machine.json drive_current_limit_a" +
                          (model_id ? " (stored model " + std::to_string(*model_id) + ")" : std::string());
  return r;
}

json requirements_json(const SourcedRequirements& requirements, const rt::loop::LiftupResult& result) {
  const auto& l = requirements.limits;
  const MetricRow rows[] = {
      {"overshoot_m", "m", &rt::loop::EndMetrics::overshoot_m, l.max_overshoot_m, kDefaultsSource,
       "ISO 14839-2 zone A/B is 0.3·C_min; 100 µm allowed during the lift"},
      {"settling_time_s", "s", &rt::loop::EndMetrics::settling_time_s, l.max_settling_time_s, kDefaultsSource,
       "last time |(x, y)| > settle_band_m after the lift command"},
      {"peak_current_a", "A", &rt::loop::EndMetrics::peak_current_a, l.max_peak_current_a * kPeakCurrentAllowance,
       requirements.peak_current_source, "drive limit + 1 % for measurement noise and quantisation"},
      {"steady_rms_current_a", "A", &rt::loop::EndMetrics::steady_rms_current_a, l.max_steady_rms_current_a,
       kDefaultsSource, "RMS over the final 0.2 s; gravity alone needs m·g/(2·K_i)"},
      {"final_error_m", "m", &rt::loop::EndMetrics::final_error_m, l.max_final_error_m, kDefaultsSource,
       "mean |(x, y)| over the final 0.2 s"},
  };
  static const char* kEnds[2] = {"D", "ND"};
  json out = json::object();
  for (const auto& row : rows) {
    json ends = json::array();
    bool all = true;
    for (int e = 0; e < 2; ++e) {
      const double v = result.ends[e].*row.value;
      const bool pass = v <= row.limit;
      all = all && pass;
      ends.push_back({{"end", kEnds[e]}, {"value", v}, {"pass", pass}});
    }
    out[row.name] = {{"limit", row.limit}, {"unit", row.unit}, {"comparison", "<="}, {"source", row.source},
                     {"note", row.note}, {"ends", ends}, {"pass", all}};
  }
  out["settling_time_s"]["settle_band_m"] = l.settle_band_m;
  out["levitation"] = {{"limit", "state levitating reached"}, {"source", "lift-up sequencer (rt::control)"},
                       {"value", result.reached_levitation}, {"pass", result.reached_levitation}};
  const bool no_trip = result.trip_cause == rt::control::TripCause::none;
  out["no_trip"] = {{"limit", "no trip"}, {"source", "supervisor (rt::control)"},
                    {"value", rt::control::to_string(result.trip_cause)}, {"pass", no_trip}};
  return out;
}

}  // namespace server::app
