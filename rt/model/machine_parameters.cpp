#include "rt/model/machine_parameters.hpp"

#include <cmath>
#include <sstream>

namespace rt::model {
namespace {

class IssueCollector {
 public:
  std::vector<ParameterIssue> issues;

  /// value must be finite and > 0
  bool positive(const std::string& field, double value) {
    if (!std::isfinite(value)) return add(field, value, "must be a finite number");
    if (value <= 0.0) return add(field, value, "must be > 0");
    return true;
  }
  bool in_range(const std::string& field, double value, double low, double high, const std::string& unit) {
    if (!positive(field, value)) return false;
    if (value < low || value > high) {
      std::ostringstream reason;
      reason << "must lie in [" << low << ", " << high << "] " << unit;
      return add(field, value, reason.str());
    }
    return true;
  }
  bool add(const std::string& field, double value, const std::string& reason) {
    issues.push_back({field, value, reason});
    return false;
  }
};

}  // namespace

std::vector<ParameterIssue> validate_machine_parameters(const MachineParameters& p) {
  IssueCollector check;
  // Ranges are generous physical plausibility bounds for a rotor carried by magnetic bearings:
  // they catch unit mistakes (mm for m, N/mm for N/m), not design choices.
  check.in_range("mass_kg", p.mass_kg, 1e-3, 1e4, "kg");
  check.in_range("transverse_inertia_kgm2", p.transverse_inertia_kgm2, 1e-7, 1e4, "kg m^2");
  check.in_range("polar_inertia_kgm2", p.polar_inertia_kgm2, 1e-8, 1e4, "kg m^2");
  const bool a_ok = check.in_range("a_m", p.a_m, 1e-4, 10.0, "m");
  const bool b_ok = check.in_range("b_m", p.b_m, 1e-4, 10.0, "m");
  const bool c_ok = check.in_range("c_m", p.c_m, 1e-4, 10.0, "m");
  const bool d_ok = check.in_range("d_m", p.d_m, 1e-4, 10.0, "m");
  check.in_range("position_stiffness_n_per_m", p.position_stiffness_n_per_m, 1.0, 1e10, "N/m");
  check.in_range("current_stiffness_n_per_a", p.current_stiffness_n_per_a, 1e-3, 1e5, "N/A");
  const bool bw_ok =
      check.in_range("current_loop_bandwidth_rad_s", p.current_loop_bandwidth_rad_s, 1.0, 1e7, "rad/s");
  check.in_range("current_loop_kp_v_per_a", p.current_loop_kp_v_per_a, 1e-6, 1e6, "V/A");
  check.in_range("current_loop_ki_v_per_a_s", p.current_loop_ki_v_per_a_s, 1e-6, 1e9, "V/(A s)");
  check.in_range("winding_resistance_ohm", p.winding_resistance_ohm, 1e-6, 1e3, "ohm");
  check.in_range("winding_inductance_h", p.winding_inductance_h, 1e-9, 10.0, "H");
  const bool gap_ok = check.in_range("air_gap_m", p.air_gap_m, 1e-6, 0.1, "m");
  const bool clearance_ok = check.in_range("backup_clearance_m", p.backup_clearance_m, 1e-6, 0.1, "m");
  const bool limit_ok = check.in_range("drive_current_limit_a", p.drive_current_limit_a, 1e-3, 1e4, "A");
  // The lower bound keeps a step IV simulation (≤ 5 s of loop time, one loop cycle per sample)
  // at ≤ 5e5 cycles, ≈ 6 s of one core on the loaded development machine; at 1e-7 s the same
  // simulation took 119 s of the single job worker. No fieldbus cycles a machine like this faster
  // than 100 kHz.
  const bool ts_ok = check.in_range("sample_time_s", p.sample_time_s, 1e-5, 0.1, "s");
  check.in_range("gravity_m_per_s2", p.gravity_m_per_s2, 0.0, 100.0, "m/s^2");

  check.in_range("axial.mass_kg", p.axial.mass_kg, 1e-3, 1e4, "kg");
  check.in_range("axial.position_stiffness_n_per_m", p.axial.position_stiffness_n_per_m, 1.0, 1e10, "N/m");
  check.in_range("axial.current_stiffness_n_per_a", p.axial.current_stiffness_n_per_a, 1e-3, 1e5, "N/A");
  check.in_range("axial.clearance_m", p.axial.clearance_m, 1e-6, 0.1, "m");
  check.in_range("axial.current_limit_a", p.axial.current_limit_a, 1e-3, 1e4, "A");

  check.in_range("bryson.max_output_deviation_m", p.bryson.max_output_deviation_m, 1e-9, 0.1, "m");
  check.in_range("bryson.max_input_a", p.bryson.max_input_a, 1e-6, 1e4, "A");
  check.positive("bryson.integral_weight", p.bryson.integral_weight);
  check.positive("bryson.integrator_gain_s", p.bryson.integrator_gain_s);
  check.in_range("bryson.observer_speed_factor", p.bryson.observer_speed_factor, 1.0, 100.0, "");

  // Cross-field consistency.
  if (a_ok && b_ok && (p.a_m + p.b_m) <= 0.0) check.add("b_m", p.b_m, "bearings must not coincide");
  if (a_ok && c_ok && p.c_m == p.a_m) check.add("c_m", p.c_m, "sensor must not sit at the bearing plane a_m");
  if (b_ok && d_ok && p.d_m == p.b_m) check.add("d_m", p.d_m, "sensor must not sit at the bearing plane b_m");
  if (gap_ok && clearance_ok && p.backup_clearance_m >= p.air_gap_m) {
    check.add("backup_clearance_m", p.backup_clearance_m, "must be smaller than air_gap_m (rotor would touch the stator)");
  }
  if (bw_ok && ts_ok && p.current_loop_bandwidth_rad_s * p.sample_time_s > 1.0) {
    check.add("current_loop_bandwidth_rad_s", p.current_loop_bandwidth_rad_s,
              "must be below 1/sample_time_s (the current loop cannot be faster than the sampling)");
  }
  if (limit_ok && check.issues.empty()) {
    const GravityCurrents gravity = gravity_holding_currents(p);
    const double needed = std::max(gravity.drive_end_a, gravity.non_drive_end_a);
    if (p.drive_current_limit_a <= needed) {
      std::ostringstream reason;
      reason << "must exceed the gravity holding current " << needed << " A";
      check.add("drive_current_limit_a", p.drive_current_limit_a, reason.str());
    }
  }
  return check.issues;
}

std::string describe_issues(const std::vector<ParameterIssue>& issues) {
  std::ostringstream out;
  for (std::size_t i = 0; i < issues.size(); ++i) {
    if (i > 0) out << "; ";
    out << issues[i].field << " = " << issues[i].value << ": " << issues[i].reason;
  }
  return out.str();
}

GravityCurrents gravity_holding_currents(const MachineParameters& p) {
  // Static balance at q = 0: F_D + F_ND = m g, moment about the CoM F_D·a = F_ND·b.
  const double weight_n = p.mass_kg * p.gravity_m_per_s2;
  const double span_m = p.a_m + p.b_m;
  return {weight_n * p.b_m / span_m / p.current_stiffness_n_per_a,
          weight_n * p.a_m / span_m / p.current_stiffness_n_per_a};
}

}  // namespace rt::model
