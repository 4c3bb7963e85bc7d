#pragma once
/// @file
/// Every machine.json value in SI units: the paper's Table 1 plus the documented assumptions
/// (backup clearance, polar inertia, current loop, drive limit, axial bearing), and the Bryson
/// defaults of the controller design (paper eqs 15-18). Plain data; `validate_machine_parameters`
/// checks sign, range and consistency and names every offending field with its value.
///
/// Geometry (docs/twin.md, "Coordinates"): q = [x, y, α_x, α_y] at the centre of mass, y vertical (gravity along −y);
/// D = drive end with bearing at −a and sensor at −c, ND = non-drive end with bearing at +b and
/// sensor at +d. a, b, c, d are given as positive distances from the centre of mass.

#include <string>
#include <vector>

namespace rt::model {

/// Axial magnetic bearing and the rotor as a point mass along z, eq. (11): m z̈ = K_x z + K_i i.
struct AxialBearingParameters {
  double mass_kg = 11.65;                      ///< moving mass (the whole rotor)
  double position_stiffness_n_per_m = 1.5e5;   ///< K_x > 0: negative (destabilising) stiffness
  double current_stiffness_n_per_a = 40.0;     ///< K_i > 0
  double clearance_m = 0.3e-3;                 ///< axial backup (touch-down) clearance
  double current_limit_a = 10.0;               ///< drive current limit of the axial drive
};

/// Bryson's rule limits and the design defaults (paper Table 1, section 6).
struct BrysonDefaults {
  double max_output_deviation_m = 25e-6;   ///< m_n in eq. (17): Q̄₁ = I / m_n²
  double max_input_a = 2.0;                ///< u_max in eq. (18): Q₂ = I / u_max²
  /// Diagonal weight of the 4 integral states in the LQR cost, Q_I = w_I·I. Its unit depends on the
  /// integrator convention x_I(k+1) = x_I(k) + g·(y(k) − r(k)): with g = 1 (paper eq. 12, default)
  /// x_I is a sum of samples in m and w_I is in 1/m²; 1e6 = 1/(1 mm)², i.e. an accumulated
  /// position sum of 1 mm (40 samples at m_n) costs as much as an output deviation of m_n.
  double integral_weight = 1e6;
  double integrator_gain_s = 1.0;          ///< g above: 1 (paper/Octave) or T_s (x_I in m·s)
  double observer_speed_factor = 10.0;     ///< observer poles this much faster (Step III: 4-10)
};

/// The radial machine: two bearingless PM motors carrying a rigid rotor (paper Table 1).
struct MachineParameters {
  double mass_kg = 11.65;                         ///< m, Table 1 (measured)
  double transverse_inertia_kgm2 = 0.232;         ///< J about a transverse axis through the CoM
  double polar_inertia_kgm2 = 7.5e-3;             ///< J_p about the spin axis (assumption)
  double a_m = 0.1075;                            ///< D-end bearing (BM) distance from CoM
  double b_m = 0.1075;                            ///< ND-end bearing distance from CoM
  double c_m = 0.211;                             ///< D-end sensor distance from CoM
  double d_m = 0.211;                             ///< ND-end sensor distance from CoM
  double position_stiffness_n_per_m = 672e3;      ///< K_x per bearing and axis (measured)
  double current_stiffness_n_per_a = 29.0;        ///< K_i per bearing and axis (measured)
  double current_loop_bandwidth_rad_s = 6283.185307179586;  ///< ω_bw of eq. (8) (assumption)
  double current_loop_kp_v_per_a = 20.546;        ///< PI: K_p = ω_bw·L (assumption)
  double current_loop_ki_v_per_a_s = 1696.46;     ///< PI: K_i = ω_bw·R (assumption)
  double winding_resistance_ohm = 0.27;           ///< R of a levitation winding
  double winding_inductance_h = 3.27e-3;          ///< L of a levitation winding
  double air_gap_m = 0.6e-3;                      ///< magnetic air gap l_δ
  double backup_clearance_m = 0.3e-3;             ///< C_min (assumption: 0.083·C_min = m_n)
  double drive_current_limit_a = 10.0;            ///< radial drive limit per axis (assumption)
  double sample_time_s = 50e-6;                   ///< T_s of the control loop (20 kHz)
  double gravity_m_per_s2 = 9.81;                 ///< g, acting along −y
  AxialBearingParameters axial;
  BrysonDefaults bryson;
};

/// One validation failure: the JSON-style dotted field name (e.g. "axial.mass_kg"), the value,
/// and why it was rejected.
struct ParameterIssue {
  std::string field;
  double value = 0.0;
  std::string reason;
};

/// Checks every field (finite, sign, range) and cross-field consistency (sensors outside the
/// bearings, backup clearance below the air gap, sample time well below 1/ω_bw, drive limit above
/// the gravity holding current). Returns an empty vector when the set is usable.
std::vector<ParameterIssue> validate_machine_parameters(const MachineParameters& parameters);

/// "field = value: reason; ..." for error messages.
std::string describe_issues(const std::vector<ParameterIssue>& issues);

/// Steady current per end holding the rotor against gravity at the centre:
/// i_g = m·g / (2·K_i) for the symmetric rotor; in general the bearing force split by the lever
/// rule, F_D = m·g·b/(a+b), F_ND = m·g·a/(a+b). Returns {i_D, i_ND} in A.
struct GravityCurrents {
  double drive_end_a = 0.0;
  double non_drive_end_a = 0.0;
};
GravityCurrents gravity_holding_currents(const MachineParameters& parameters);

}  // namespace rt::model
