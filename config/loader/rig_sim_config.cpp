#include "config/loader/rig_sim_config.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

namespace cfg {
namespace {

using nlohmann::json;
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string format_value(const json& v) { return v.dump(); }

[[noreturn]] void fail(const std::string& key, const std::string& what) {
  throw RigSimConfigError(key, "rig-sim.json: " + key + ": " + what);
}

/// Reads one group, remembering which keys were consumed so unknown keys can be reported.
class GroupReader {
 public:
  GroupReader(const json& document, const char* group) : group_(group) {
    if (!document.contains(group)) fail(group_, "missing group");
    node_ = &document.at(group);
    if (!node_->is_object()) fail(group_, "must be an object, got " + format_value(*node_));
  }

  /// value in (0, hi]
  double positive(const char* key, double hi = kInf) {
    const double v = number(key);
    if (!(v > 0.0) || v > hi) fail(name(key) + ".value", "= " + repr(v) + ": must be > 0" + upper(hi));
    return v;
  }
  /// value in [0, hi]
  double non_negative(const char* key, double hi = kInf) {
    const double v = number(key);
    if (!(v >= 0.0) || v > hi) fail(name(key) + ".value", "= " + repr(v) + ": must be >= 0" + upper(hi));
    return v;
  }
  /// value in [lo, hi]
  double in_range(const char* key, double lo, double hi) {
    const double v = number(key);
    if (!(v >= lo && v <= hi))
      fail(name(key) + ".value", "= " + repr(v) + ": must be in [" + repr(lo) + ", " + repr(hi) + "]");
    return v;
  }
  int integer(const char* key, int lo, int hi) {
    const json& v = value(key);
    if (!v.is_number_integer()) fail(name(key) + ".value", "= " + format_value(v) + ": must be an integer");
    const auto i = v.get<long long>();
    if (i < lo || i > hi)
      fail(name(key) + ".value", "= " + std::to_string(i) + ": must be in [" + std::to_string(lo) + ", " +
                                     std::to_string(hi) + "]");
    return static_cast<int>(i);
  }
  std::uint64_t unsigned_integer(const char* key) {
    const json& v = value(key);
    if (!v.is_number_unsigned()) fail(name(key) + ".value", "= " + format_value(v) + ": must be an unsigned integer");
    return v.get<std::uint64_t>();
  }
  bool boolean(const char* key) {
    const json& v = value(key);
    if (!v.is_boolean()) fail(name(key) + ".value", "= " + format_value(v) + ": must be true or false");
    return v.get<bool>();
  }
  /// Rejects keys that were not read (typos), except '_' comments.
  void finish() const {
    for (const auto& [key, unused] : node_->items()) {
      if (!key.empty() && key[0] == '_') continue;
      if (seen_.count(key) == 0) fail(group_ + "." + key, "unknown key");
    }
  }

 private:
  std::string name(const char* key) const { return group_ + "." + key; }
  static std::string repr(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }
  static std::string upper(double hi) { return std::isinf(hi) ? "" : " and <= " + repr(hi); }

  const json& value(const char* key) {
    seen_.insert(key);
    if (!node_->contains(key)) fail(name(key), "missing");
    const json& entry = node_->at(key);
    if (!entry.is_object()) fail(name(key), "must be {\"value\": ..., \"source\": ...}, got " + format_value(entry));
    for (const auto& [k, unused] : entry.items())
      if (k != "value" && k != "source") fail(name(key) + "." + k, "unknown key (only value and source)");
    if (!entry.contains("source") || !entry.at("source").is_string() || entry.at("source").get<std::string>().empty())
      fail(name(key) + ".source", "missing or empty: every parameter states where its value comes from");
    if (!entry.contains("value")) fail(name(key) + ".value", "missing");
    return entry.at("value");
  }
  double number(const char* key) {
    const json& v = value(key);
    if (!v.is_number()) fail(name(key) + ".value", "= " + format_value(v) + ": must be a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(name(key) + ".value", "= " + format_value(v) + ": must be finite");
    return d;
  }

  std::string group_;
  const json* node_ = nullptr;
  std::set<std::string> seen_;
};

void read_drive(const json& doc, const char* group, rt::twin::DriveParameters& d, bool may_have_flux) {
  GroupReader g(doc, group);
  d.winding_resistance_ohm = g.positive("winding_resistance_ohm", 100.0);
  d.winding_inductance_h = g.positive("winding_inductance_h", 1.0);
  d.tuning_resistance_ohm = g.positive("tuning_resistance_ohm", 100.0);
  d.tuning_inductance_h = g.positive("tuning_inductance_h", 1.0);
  d.current_loop_bandwidth_hz = g.positive("current_loop_bandwidth_hz", 20000.0);
  d.current_sample_time_s = g.positive("current_sample_time_s", 1e-3);
  d.delay_samples = g.integer("delay_samples", 0, 4);
  d.current_limit_a = g.positive("current_limit_a", 1000.0);
  d.voltage_limit_v = g.positive("voltage_limit_v", 10000.0);
  d.overcurrent_trip_a = g.positive("overcurrent_trip_a", 1000.0);
  d.current_noise_a = g.non_negative("current_noise_a", 10.0);
  d.pm_flux_linkage_wb = may_have_flux ? g.non_negative("pm_flux_linkage_wb", 10.0) : g.in_range("pm_flux_linkage_wb", 0.0, 0.0);
  g.finish();
  if (d.overcurrent_trip_a < d.current_limit_a)
    fail(std::string(group) + ".overcurrent_trip_a", "= " + std::to_string(d.overcurrent_trip_a) +
                                                         ": must not be below current_limit_a");
}

bool divides(double whole, double part) {
  const double ratio = whole / part;
  return ratio >= 1.0 - 1e-9 && std::abs(ratio - std::round(ratio)) < 1e-9;
}

}  // namespace

rt::twin::RigSimParameters rig_sim_parameters_from_json(const json& doc) {
  if (!doc.is_object()) fail("(document)", "must be a JSON object");
  static const std::set<std::string> groups = {"rotor", "bending", "bearing_d", "bearing_nd", "levitation_drive",
                                               "torque_drive", "axial_drive", "motor", "axial", "backup",
                                               "sensors", "unbalance", "simulation"};
  for (const auto& [key, unused] : doc.items())
    if (!key.empty() && key[0] != '_' && groups.count(key) == 0) fail(key, "unknown group");

  rt::twin::RigSimParameters p;
  {
    GroupReader g(doc, "rotor");
    auto& r = p.rotor;
    r.mass_kg = g.positive("mass_kg", 1000.0);
    r.transverse_inertia_kgm2 = g.positive("transverse_inertia_kgm2", 100.0);
    r.polar_inertia_kgm2 = g.positive("polar_inertia_kgm2", 100.0);
    r.bearing_d_z_m = g.in_range("bearing_d_z_m", -5.0, -1e-4);
    r.bearing_nd_z_m = g.in_range("bearing_nd_z_m", 1e-4, 5.0);
    r.sensor_d_z_m = g.in_range("sensor_d_z_m", -5.0, -1e-4);
    r.sensor_nd_z_m = g.in_range("sensor_nd_z_m", 1e-4, 5.0);
    r.backup_d_z_m = g.in_range("backup_d_z_m", -5.0, -1e-4);
    r.backup_nd_z_m = g.in_range("backup_nd_z_m", 1e-4, 5.0);
    r.gravity_m_per_s2 = g.in_range("gravity_m_per_s2", 0.0, 20.0);
    g.finish();
  }
  {
    GroupReader g(doc, "bending");
    auto& b = p.bending;
    b.frequency_hz = g.positive("frequency_hz", 5000.0);
    b.damping_ratio = g.in_range("damping_ratio", 0.0, 0.5);
    b.shape_bearing_d = g.in_range("shape_bearing_d", -10.0, 10.0);
    b.shape_bearing_nd = g.in_range("shape_bearing_nd", -10.0, 10.0);
    b.shape_sensor_d = g.in_range("shape_sensor_d", -10.0, 10.0);
    b.shape_sensor_nd = g.in_range("shape_sensor_nd", -10.0, 10.0);
    b.shape_backup_d = g.in_range("shape_backup_d", -10.0, 10.0);
    b.shape_backup_nd = g.in_range("shape_backup_nd", -10.0, 10.0);
    g.finish();
  }
  for (auto [group, bearing] : {std::pair{"bearing_d", &p.bearing_d}, std::pair{"bearing_nd", &p.bearing_nd}}) {
    GroupReader g(doc, group);
    bearing->position_stiffness_n_per_m = g.non_negative("position_stiffness_n_per_m", 1e9);
    bearing->current_stiffness_n_per_a = g.positive("current_stiffness_n_per_a", 1e4);
    g.finish();
  }
  read_drive(doc, "levitation_drive", p.levitation_drive, false);
  read_drive(doc, "torque_drive", p.torque_drive, true);
  read_drive(doc, "axial_drive", p.axial_drive, false);
  {
    GroupReader g(doc, "motor");
    auto& m = p.motor;
    m.pole_pairs = g.integer("pole_pairs", 1, 16);
    m.cross_coupling_factor_d = g.in_range("cross_coupling_factor_d", 0.0, 2.0);
    m.cross_coupling_factor_nd = g.in_range("cross_coupling_factor_nd", 0.0, 2.0);
    m.viscous_friction_nm_s_per_rad = g.non_negative("viscous_friction_nm_s_per_rad", 1.0);
    m.coulomb_friction_nm = g.non_negative("coulomb_friction_nm", 100.0);
    g.finish();
  }
  {
    GroupReader g(doc, "axial");
    auto& a = p.axial;
    a.position_stiffness_n_per_m = g.non_negative("position_stiffness_n_per_m", 1e9);
    a.current_stiffness_n_per_a = g.positive("current_stiffness_n_per_a", 1e4);
    a.clearance_m = g.positive("clearance_m", 0.01);
    a.initial_position_m = g.in_range("initial_position_m", -a.clearance_m, a.clearance_m);
    g.finish();
  }
  {
    GroupReader g(doc, "backup");
    auto& b = p.backup;
    b.radial_clearance_m = g.positive("radial_clearance_m", 0.01);
    b.contact_stiffness_n_per_m = g.positive("contact_stiffness_n_per_m", 1e10);
    b.contact_damping_n_s_per_m = g.non_negative("contact_damping_n_s_per_m", 1e7);
    b.friction_coefficient = g.non_negative("friction_coefficient", 2.0);
    b.friction_reference_speed_m_per_s = g.positive("friction_reference_speed_m_per_s", 10.0);
    b.rotor_radius_m = g.positive("rotor_radius_m", 1.0);
    b.axial_contact_stiffness_n_per_m = g.positive("axial_contact_stiffness_n_per_m", 1e10);
    b.axial_contact_damping_n_s_per_m = g.non_negative("axial_contact_damping_n_s_per_m", 1e7);
    g.finish();
  }
  {
    GroupReader g(doc, "sensors");
    auto& s = p.sensors;
    s.radial_noise_m = g.non_negative("radial_noise_m", 1e-4);
    s.axial_noise_m = g.non_negative("axial_noise_m", 1e-4);
    s.lsb_m = g.non_negative("lsb_m", 1e-5);
    s.runout_1x_d_m = g.non_negative("runout_1x_d_m", 1e-4);
    s.runout_1x_d_phase_rad = g.in_range("runout_1x_d_phase_rad", -7.0, 7.0);
    s.runout_1x_nd_m = g.non_negative("runout_1x_nd_m", 1e-4);
    s.runout_1x_nd_phase_rad = g.in_range("runout_1x_nd_phase_rad", -7.0, 7.0);
    s.runout_2x_d_m = g.non_negative("runout_2x_d_m", 1e-4);
    s.runout_2x_d_phase_rad = g.in_range("runout_2x_d_phase_rad", -7.0, 7.0);
    s.runout_2x_nd_m = g.non_negative("runout_2x_nd_m", 1e-4);
    s.runout_2x_nd_phase_rad = g.in_range("runout_2x_nd_phase_rad", -7.0, 7.0);
    s.zero_offset_x_d_m = g.in_range("zero_offset_x_d_m", -1e-4, 1e-4);
    s.zero_offset_y_d_m = g.in_range("zero_offset_y_d_m", -1e-4, 1e-4);
    s.zero_offset_x_nd_m = g.in_range("zero_offset_x_nd_m", -1e-4, 1e-4);
    s.zero_offset_y_nd_m = g.in_range("zero_offset_y_nd_m", -1e-4, 1e-4);
    g.finish();
  }
  {
    GroupReader g(doc, "unbalance");
    auto& u = p.unbalance;
    u.d_kg_m = g.non_negative("d_kg_m", 1e-2);
    u.d_phase_rad = g.in_range("d_phase_rad", -7.0, 7.0);
    u.nd_kg_m = g.non_negative("nd_kg_m", 1e-2);
    u.nd_phase_rad = g.in_range("nd_phase_rad", -7.0, 7.0);
    g.finish();
  }
  {
    GroupReader g(doc, "simulation");
    auto& s = p.simulation;
    s.cycle_time_s = g.positive("cycle_time_s", 1e-2);
    s.contact_substeps = g.integer("contact_substeps", 1, 1000);
    s.gyro_refresh_rad_per_s = g.positive("gyro_refresh_rad_per_s", 100.0);
    s.seed = g.unsigned_integer("seed");
    s.start_on_backup_bearings = g.boolean("start_on_backup_bearings");
    g.finish();
  }
  // Cross-field consistency.
  for (auto [group, d] : {std::pair{"levitation_drive", &p.levitation_drive}, std::pair{"torque_drive", &p.torque_drive},
                          std::pair{"axial_drive", &p.axial_drive}}) {
    if (!divides(p.simulation.cycle_time_s, d->current_sample_time_s))
      fail(std::string(group) + ".current_sample_time_s",
           "= " + std::to_string(d->current_sample_time_s) + ": must divide simulation.cycle_time_s");
    if (std::abs(d->current_sample_time_s - p.levitation_drive.current_sample_time_s) > 1e-12)
      fail(std::string(group) + ".current_sample_time_s", "= " + std::to_string(d->current_sample_time_s) +
                                                              ": all drives share one current-sample period");
  }
  if (!(p.rotor.sensor_d_z_m < p.rotor.bearing_d_z_m && p.rotor.sensor_nd_z_m > p.rotor.bearing_nd_z_m))
    fail("rotor.sensor_d_z_m", "sensors must lie outside the bearings (|sensor z| > |bearing z|)");
  return p;
}

rt::twin::RigSimParameters load_rig_sim_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw RigSimConfigError("(file)", "rig-sim.json: cannot open " + path);
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::parse_error& e) {
    throw RigSimConfigError("(file)", "rig-sim.json: " + path + " is not valid JSON: " + e.what());
  }
  return rig_sim_parameters_from_json(doc);
}

}  // namespace cfg
