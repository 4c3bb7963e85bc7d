#include "rt/twin/digital_twin.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

namespace rt::twin {
namespace {
constexpr std::size_t kAxial = static_cast<std::size_t>(bus::DriveIndex::axial);
constexpr std::size_t kLevD = static_cast<std::size_t>(bus::DriveIndex::levitation_d);
constexpr std::size_t kLevNd = static_cast<std::size_t>(bus::DriveIndex::levitation_nd);
constexpr std::size_t kTorqueD = static_cast<std::size_t>(bus::DriveIndex::torque_d);
constexpr std::size_t kTorqueNd = static_cast<std::size_t>(bus::DriveIndex::torque_nd);

/// Exact ZOH discretisation of m z̈ = K z + F over h (K ≥ 0 negative stiffness).
void axial_discretisation(double mass, double k, double h, Eigen::Matrix2d& phi, Eigen::Vector2d& gamma) {
  if (k <= 0.0) {
    phi << 1.0, h, 0.0, 1.0;
    gamma << h * h / (2.0 * mass), h / mass;
    return;
  }
  const double lambda = std::sqrt(k / mass);
  const double ch = std::cosh(lambda * h);
  const double sh = std::sinh(lambda * h);
  phi << ch, sh / lambda, lambda * sh, ch;
  gamma << (ch - 1.0) / k, sh / (lambda * mass);
}

/// Complex product without the NaN/Inf recovery of __muldc3 (operands here are always finite).
inline std::complex<double> mul(std::complex<double> a, std::complex<double> b) {
  return {a.real() * b.real() - a.imag() * b.imag(), a.real() * b.imag() + a.imag() * b.real()};
}

/// Round to nearest and saturate to int32 (non-finite → 0), like rt::bus::metres_to_nanometres,
/// but without the libm call: adding 1.5·2^52 rounds to nearest in the FPU (ties to even, which
/// differs from std::round only on exact .5 values).
inline std::int32_t round_to_int32(double value) {
  if (!(value > -2147483648.0)) return value != value ? 0 : std::numeric_limits<std::int32_t>::min();
  if (!(value < 2147483647.0)) return std::numeric_limits<std::int32_t>::max();
  constexpr double shifter = 6755399441055744.0;  // 1.5·2^52
  const double shifted = value + shifter;  // IEEE semantics (no -ffast-math) keep this step
  return static_cast<std::int32_t>(shifted - shifter);
}

bool divides(double whole, double part) {
  const double ratio = whole / part;
  return ratio >= 1.0 - 1e-9 && std::abs(ratio - std::round(ratio)) < 1e-9;
}

std::complex<double> torque_coupling(const DriveModel& torque, double factor) {
  const double psi = torque.parameters().pm_flux_linkage_wb;
  if (psi <= 0.0 || factor == 0.0) return {1.0, 0.0};
  const double g = factor * torque.parameters().winding_inductance_h / psi;
  return {1.0 + g * torque.current_a(), g * torque.current_b()};
}
}  // namespace

const char* first_invalid_rig_sim_field(const RigSimParameters& p) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  const auto& r = p.rotor;
  if (!positive(r.mass_kg)) return "rotor.mass_kg";
  if (!positive(r.transverse_inertia_kgm2)) return "rotor.transverse_inertia_kgm2";
  if (!positive(r.polar_inertia_kgm2)) return "rotor.polar_inertia_kgm2";
  if (!(std::isfinite(r.bearing_d_z_m) && r.bearing_d_z_m < 0.0)) return "rotor.bearing_d_z_m";
  if (!positive(r.bearing_nd_z_m)) return "rotor.bearing_nd_z_m";
  if (!(std::isfinite(r.sensor_d_z_m) && r.sensor_d_z_m < 0.0)) return "rotor.sensor_d_z_m";
  if (!positive(r.sensor_nd_z_m)) return "rotor.sensor_nd_z_m";
  if (!(std::isfinite(r.backup_d_z_m) && r.backup_d_z_m < 0.0)) return "rotor.backup_d_z_m";
  if (!positive(r.backup_nd_z_m)) return "rotor.backup_nd_z_m";
  if (!non_negative(r.gravity_m_per_s2)) return "rotor.gravity_m_per_s2";
  const auto& b = p.bending;
  if (!positive(b.frequency_hz)) return "bending.frequency_hz";
  if (!(non_negative(b.damping_ratio) && b.damping_ratio < 1.0)) return "bending.damping_ratio";
  for (double v : {b.shape_bearing_d, b.shape_bearing_nd, b.shape_sensor_d, b.shape_sensor_nd, b.shape_backup_d,
                   b.shape_backup_nd})
    if (!std::isfinite(v)) return "bending.shape_*";
  if (!non_negative(p.bearing_d.position_stiffness_n_per_m)) return "bearing_d.position_stiffness_n_per_m";
  if (!positive(p.bearing_d.current_stiffness_n_per_a)) return "bearing_d.current_stiffness_n_per_a";
  if (!non_negative(p.bearing_nd.position_stiffness_n_per_m)) return "bearing_nd.position_stiffness_n_per_m";
  if (!positive(p.bearing_nd.current_stiffness_n_per_a)) return "bearing_nd.current_stiffness_n_per_a";
  struct NamedDrive { const DriveParameters* d; const char* names[12]; };
  const NamedDrive drives[] = {
      {&p.levitation_drive, {"levitation_drive.winding_resistance_ohm", "levitation_drive.winding_inductance_h",
                             "levitation_drive.tuning_resistance_ohm", "levitation_drive.tuning_inductance_h",
                             "levitation_drive.current_loop_bandwidth_hz", "levitation_drive.current_sample_time_s",
                             "levitation_drive.delay_samples", "levitation_drive.current_limit_a",
                             "levitation_drive.voltage_limit_v", "levitation_drive.overcurrent_trip_a",
                             "levitation_drive.current_noise_a", "levitation_drive.pm_flux_linkage_wb"}},
      {&p.torque_drive, {"torque_drive.winding_resistance_ohm", "torque_drive.winding_inductance_h",
                         "torque_drive.tuning_resistance_ohm", "torque_drive.tuning_inductance_h",
                         "torque_drive.current_loop_bandwidth_hz", "torque_drive.current_sample_time_s",
                         "torque_drive.delay_samples", "torque_drive.current_limit_a", "torque_drive.voltage_limit_v",
                         "torque_drive.overcurrent_trip_a", "torque_drive.current_noise_a",
                         "torque_drive.pm_flux_linkage_wb"}},
      {&p.axial_drive, {"axial_drive.winding_resistance_ohm", "axial_drive.winding_inductance_h",
                        "axial_drive.tuning_resistance_ohm", "axial_drive.tuning_inductance_h",
                        "axial_drive.current_loop_bandwidth_hz", "axial_drive.current_sample_time_s",
                        "axial_drive.delay_samples", "axial_drive.current_limit_a", "axial_drive.voltage_limit_v",
                        "axial_drive.overcurrent_trip_a", "axial_drive.current_noise_a",
                        "axial_drive.pm_flux_linkage_wb"}},
  };
  if (!positive(p.simulation.cycle_time_s)) return "simulation.cycle_time_s";
  for (const auto& nd : drives) {
    const DriveParameters& d = *nd.d;
    if (!positive(d.winding_resistance_ohm)) return nd.names[0];
    if (!positive(d.winding_inductance_h)) return nd.names[1];
    if (!positive(d.tuning_resistance_ohm)) return nd.names[2];
    if (!positive(d.tuning_inductance_h)) return nd.names[3];
    if (!positive(d.current_loop_bandwidth_hz)) return nd.names[4];
    if (!positive(d.current_sample_time_s) || !divides(p.simulation.cycle_time_s, d.current_sample_time_s) ||
        std::abs(d.current_sample_time_s - p.levitation_drive.current_sample_time_s) > 1e-12)
      return nd.names[5];
    if (d.delay_samples < 0 || d.delay_samples > DriveModel::kMaxDelaySamples) return nd.names[6];
    if (!positive(d.current_limit_a)) return nd.names[7];
    if (!positive(d.voltage_limit_v)) return nd.names[8];
    if (!positive(d.overcurrent_trip_a)) return nd.names[9];
    if (!non_negative(d.current_noise_a)) return nd.names[10];
    if (!non_negative(d.pm_flux_linkage_wb)) return nd.names[11];
  }
  const auto& m = p.motor;
  if (m.pole_pairs < 1 || m.pole_pairs > 16) return "motor.pole_pairs";
  if (!non_negative(m.cross_coupling_factor_d)) return "motor.cross_coupling_factor_d";
  if (!non_negative(m.cross_coupling_factor_nd)) return "motor.cross_coupling_factor_nd";
  if (!non_negative(m.viscous_friction_nm_s_per_rad)) return "motor.viscous_friction_nm_s_per_rad";
  if (!non_negative(m.coulomb_friction_nm)) return "motor.coulomb_friction_nm";
  const auto& a = p.axial;
  if (!non_negative(a.position_stiffness_n_per_m)) return "axial.position_stiffness_n_per_m";
  if (!positive(a.current_stiffness_n_per_a)) return "axial.current_stiffness_n_per_a";
  if (!positive(a.clearance_m)) return "axial.clearance_m";
  if (!(std::isfinite(a.initial_position_m) && std::abs(a.initial_position_m) <= a.clearance_m))
    return "axial.initial_position_m";
  const auto& bb = p.backup;
  if (!positive(bb.radial_clearance_m)) return "backup.radial_clearance_m";
  if (!positive(bb.contact_stiffness_n_per_m)) return "backup.contact_stiffness_n_per_m";
  if (!non_negative(bb.contact_damping_n_s_per_m)) return "backup.contact_damping_n_s_per_m";
  if (!non_negative(bb.friction_coefficient)) return "backup.friction_coefficient";
  if (!positive(bb.friction_reference_speed_m_per_s)) return "backup.friction_reference_speed_m_per_s";
  if (!positive(bb.rotor_radius_m)) return "backup.rotor_radius_m";
  if (!positive(bb.axial_contact_stiffness_n_per_m)) return "backup.axial_contact_stiffness_n_per_m";
  if (!non_negative(bb.axial_contact_damping_n_s_per_m)) return "backup.axial_contact_damping_n_s_per_m";
  const auto& s = p.sensors;
  if (!non_negative(s.radial_noise_m)) return "sensors.radial_noise_m";
  if (!non_negative(s.axial_noise_m)) return "sensors.axial_noise_m";
  if (!non_negative(s.lsb_m)) return "sensors.lsb_m";
  for (double v : {s.runout_1x_d_m, s.runout_1x_nd_m, s.runout_2x_d_m, s.runout_2x_nd_m})
    if (!non_negative(v)) return "sensors.runout_*_m";
  for (double v : {s.zero_offset_x_d_m, s.zero_offset_y_d_m, s.zero_offset_x_nd_m, s.zero_offset_y_nd_m})
    if (!(std::abs(v) < p.backup.radial_clearance_m)) return "sensors.zero_offset_*_m";
  for (double v : {s.runout_1x_d_phase_rad, s.runout_1x_nd_phase_rad, s.runout_2x_d_phase_rad,
                   s.runout_2x_nd_phase_rad, p.unbalance.d_phase_rad, p.unbalance.nd_phase_rad})
    if (!std::isfinite(v)) return "*_phase_rad";
  if (!non_negative(p.unbalance.d_kg_m)) return "unbalance.d_kg_m";
  if (!non_negative(p.unbalance.nd_kg_m)) return "unbalance.nd_kg_m";
  if (p.simulation.contact_substeps < 1 || p.simulation.contact_substeps > 1000) return "simulation.contact_substeps";
  if (!positive(p.simulation.gyro_refresh_rad_per_s)) return "simulation.gyro_refresh_rad_per_s";
  return nullptr;
}

DigitalTwin::DigitalTwin(const RigSimParameters& p) : parameters_(p) {
  if (const char* field = first_invalid_rig_sim_field(p)) {
    throw std::invalid_argument(std::string("rig-sim parameters: invalid value of ") + field);
  }
  sample_time_s_ = p.levitation_drive.current_sample_time_s;
  samples_per_cycle_ = static_cast<int>(std::lround(p.simulation.cycle_time_s / sample_time_s_));
  contact_step_s_ = sample_time_s_ / p.simulation.contact_substeps;
  mechanics_ = RotorMechanics(p, sample_time_s_, contact_step_s_);
  gravity_force_.setZero();
  gravity_force_(1) = -p.rotor.mass_kg * p.rotor.gravity_m_per_s2;
  axial_discretisation(p.rotor.mass_kg, p.axial.position_stiffness_n_per_m, sample_time_s_, axial_phi_, axial_gamma_);
  axial_discretisation(p.rotor.mass_kg, p.axial.position_stiffness_n_per_m, contact_step_s_, axial_phi_contact_,
                       axial_gamma_contact_);
  drives_[kAxial] = DriveModel(p.axial_drive, true);
  drives_[kLevD] = DriveModel(p.levitation_drive, false);
  drives_[kLevNd] = DriveModel(p.levitation_drive, false);
  drives_[kTorqueD] = DriveModel(p.torque_drive, false);
  drives_[kTorqueNd] = DriveModel(p.torque_drive, false);
  unbalance_phase_d_ = std::polar(p.unbalance.d_kg_m, p.unbalance.d_phase_rad);
  unbalance_phase_nd_ = std::polar(p.unbalance.nd_kg_m, p.unbalance.nd_phase_rad);
  const auto& s = p.sensors;
  runout_[0] = std::polar(s.runout_1x_d_m, s.runout_1x_d_phase_rad);
  runout_[1] = std::polar(s.runout_1x_nd_m, s.runout_1x_nd_phase_rad);
  runout_[2] = std::polar(s.runout_2x_d_m, s.runout_2x_d_phase_rad);
  runout_[3] = std::polar(s.runout_2x_nd_m, s.runout_2x_nd_phase_rad);
  noise_.reseed(p.simulation.seed);
  if (p.simulation.start_on_backup_bearings) {
    // Resting on the backup bearings: start at the contact and let the rotor settle (drives off)
    // for 0.1 s before t = 0, so the run begins in static equilibrium on the rings.
    radial_(1) = -p.backup.radial_clearance_m;
    axial_z_ = p.axial.initial_position_m;
    const auto settle_cycles = static_cast<int>(std::lround(0.1 / p.simulation.cycle_time_s));
    for (int k = 0; k < settle_cycles; ++k) step();
    time_s_ = 0.0;
    cycles_ = 0;
  } else {
    axial_z_ = 0.0;
  }
  latch_inputs();
}

void DigitalTwin::apply_outputs(const bus::ProcessOutputs& outputs) {
  for (std::size_t k = 0; k < bus::kDriveCount; ++k) {
    const auto& o = outputs.drives[k];
    drives_[k].set_command(o.controlword, bus::milliamps_to_amps(o.current_ref_a_ma),
                           bus::milliamps_to_amps(o.current_ref_b_ma));
  }
}

void DigitalTwin::inject_drive_fault(bus::DriveIndex drive, std::uint16_t error_code) {
  drives_[index(drive)].inject_fault(error_code);
}

void DigitalTwin::step() {
  forces_.in_contact = false;
  for (int k = 0; k < samples_per_cycle_; ++k) current_sample();
  time_s_ += parameters_.simulation.cycle_time_s;
  ++cycles_;
  latch_inputs();
}

std::complex<double> DigitalTwin::rotation_at(double theta) {
  // At standstill (identification) θ does not change: skip the sin/cos.
  if (theta != rotation_theta_) {
    rotation_theta_ = theta;
    rotation_ = std::complex<double>(std::cos(theta), std::sin(theta));
  }
  return rotation_;
}

bool DigitalTwin::contact_possible() const {
  // Displacement and velocity at both backup planes, written out (W(z) rows) because this runs
  // every current sample: x(z) = x + z·α_y + φ·η_x, y(z) = y + z·α_x + φ·η_y.
  const double reach = parameters_.backup.radial_clearance_m - 1e-6;
  const double* s = radial_.data();
  const double planes[2][2] = {{parameters_.rotor.backup_d_z_m, parameters_.bending.shape_backup_d},
                               {parameters_.rotor.backup_nd_z_m, parameters_.bending.shape_backup_nd}};
  for (const auto& plane : planes) {
    const double z = plane[0], phi = plane[1];
    const double x = s[0] + z * s[3] + phi * s[4];
    const double y = s[1] + z * s[2] + phi * s[5];
    const double vx = s[6] + z * s[9] + phi * s[10];
    const double vy = s[7] + z * s[8] + phi * s[11];
    const double r = std::sqrt(x * x + y * y);
    const double v = std::sqrt(vx * vx + vy * vy);
    if (r + 2.0 * v * sample_time_s_ >= reach) return true;
  }
  return false;
}

bool DigitalTwin::contact_resting() const {
  // Below this speed of both backup planes (and of the surface slip Ω·R) the rotor rests on the
  // rings: 0.1 mm/s moves it 2.5 nm in a sample, against a resting penetration of ≈ 5 µm.
  constexpr double kRestingSpeed_m_per_s = 1e-4;
  if (std::abs(omega_) * parameters_.backup.rotor_radius_m >= kRestingSpeed_m_per_s) return false;
  const double* s = radial_.data();
  const double planes[2][2] = {{parameters_.rotor.backup_d_z_m, parameters_.bending.shape_backup_d},
                               {parameters_.rotor.backup_nd_z_m, parameters_.bending.shape_backup_nd}};
  for (const auto& plane : planes) {
    const double z = plane[0], phi = plane[1];
    const double vx = s[6] + z * s[9] + phi * s[10];
    const double vy = s[7] + z * s[8] + phi * s[11];
    if (vx * vx + vy * vy >= kRestingSpeed_m_per_s * kRestingSpeed_m_per_s) return false;
  }
  return true;
}

bool DigitalTwin::axial_contact_possible() const {
  return std::abs(axial_z_) + 2.0 * std::abs(axial_zdot_) * sample_time_s_ >= parameters_.axial.clearance_m - 1e-6;
}

void DigitalTwin::current_sample() {
  const auto& p = parameters_;
  const int pole_pairs = p.motor.pole_pairs;
  for (auto& d : drives_) d.update(pole_pairs * omega_);
  mechanics_.prepare(omega_);

  const std::complex<double> rotation = rotation_at(theta_);
  std::complex<double> rotation_e(1.0, 0.0);
  for (int k = 0; k < pole_pairs; ++k) rotation_e = mul(rotation_e, rotation);

  const DriveModel& lev_d = drives_[kLevD];
  const DriveModel& lev_nd = drives_[kLevNd];
  const std::complex<double> force_d =
      p.bearing_d.current_stiffness_n_per_a *
      mul(mul(std::complex<double>(lev_d.current_a(), lev_d.current_b()), rotation_e),
          torque_coupling(drives_[kTorqueD], p.motor.cross_coupling_factor_d));
  const std::complex<double> force_nd =
      p.bearing_nd.current_stiffness_n_per_a *
      mul(mul(std::complex<double>(lev_nd.current_a(), lev_nd.current_b()), rotation_e),
          torque_coupling(drives_[kTorqueNd], p.motor.cross_coupling_factor_nd));
  const double omega_sq = omega_ * omega_;
  const std::complex<double> unbalance_d = omega_sq * mul(unbalance_phase_d_, rotation);
  const std::complex<double> unbalance_nd = omega_sq * mul(unbalance_phase_nd_, rotation);
  const Eigen::Vector2d applied_d(force_d.real() + unbalance_d.real(), force_d.imag() + unbalance_d.imag());
  const Eigen::Vector2d applied_nd(force_nd.real() + unbalance_nd.real(), force_nd.imag() + unbalance_nd.imag());
  const RotorMechanics::Coordinates q = gravity_force_ + mechanics_.bearing_d().transpose() * applied_d +
                                        mechanics_.bearing_nd().transpose() * applied_nd;
  const auto coords = radial_.head<6>();
  forces_.bearing_d_n = Eigen::Vector2d(force_d.real(), force_d.imag()) +
                        p.bearing_d.position_stiffness_n_per_m * (mechanics_.bearing_d() * coords);
  forces_.bearing_nd_n = Eigen::Vector2d(force_nd.real(), force_nd.imag()) +
                         p.bearing_nd.position_stiffness_n_per_m * (mechanics_.bearing_nd() * coords);
  const double motor_torque =
      1.5 * pole_pairs *
      (drives_[kTorqueD].parameters().pm_flux_linkage_wb * drives_[kTorqueD].current_b() +
       drives_[kTorqueNd].parameters().pm_flux_linkage_wb * drives_[kTorqueNd].current_b());
  forces_.motor_torque_nm = motor_torque;

  const double jp = p.rotor.polar_inertia_kgm2;
  auto advance_spin = [&](double h, double contact_torque) {
    double drag = p.motor.viscous_friction_nm_s_per_rad * omega_;
    if (p.motor.coulomb_friction_nm > 0.0) drag += p.motor.coulomb_friction_nm * std::tanh(omega_ / 0.1);
    omega_ += (motor_torque + contact_torque - drag) / jp * h;
    theta_ += omega_ * h;
    if (theta_ >= 2.0 * std::numbers::pi || theta_ < 0.0) theta_ -= 2.0 * std::numbers::pi * std::floor(theta_ / (2.0 * std::numbers::pi));
  };

  if (clamped_) {
    radial_.tail<6>().setZero();
    forces_.backup_d_n.setZero();
    forces_.backup_nd_n.setZero();
    advance_spin(sample_time_s_, 0.0);
  } else if (contact_possible()) {
    // Heun (explicit trapezoidal) on the contact force over each micro-step: the linear part is
    // still exact, the contact force is averaged between the start and a predicted end, which makes
    // the landing trajectory converge with h² instead of h. A rotor resting on the rings (no plane
    // moving, no slip) takes one such step over the whole sample: its contact oscillation (≈ 460 Hz)
    // is resolved 80 times per period even so and the rest position is the same force balance, at a
    // tenth of the work of a landed twin's cycle.
    const auto& wd = mechanics_.backup_d();
    const auto& wnd = mechanics_.backup_nd();
    const bool resting = contact_resting();
    const int n = resting ? 1 : p.simulation.contact_substeps;
    const double h = resting ? sample_time_s_ : contact_step_s_;
    for (int k = 0; k < n; ++k) {
      const RadialContact cd = radial_contact(wd * radial_.head<6>(), wd * radial_.tail<6>(), omega_, p.backup);
      const RadialContact cnd = radial_contact(wnd * radial_.head<6>(), wnd * radial_.tail<6>(), omega_, p.backup);
      // Predictor and corrector share Φ_c·s; only the Γ_c·Q part differs (same operations, in the
      // same order, as two full steps, so the result is bit-identical at half the 12 × 12 work).
      const RotorMechanics::State free =
          resting ? mechanics_.free_response(radial_) : mechanics_.contact_free_response(radial_, omega_);
      const RotorMechanics::Coordinates q_start = q + wd.transpose() * cd.force_n + wnd.transpose() * cnd.force_n;
      const RotorMechanics::State predicted =
          resting ? mechanics_.add_input(free, q_start) : mechanics_.add_contact_input(free, q_start);
      const RadialContact cd_end = radial_contact(wd * predicted.head<6>(), wd * predicted.tail<6>(), omega_, p.backup);
      const RadialContact cnd_end =
          radial_contact(wnd * predicted.head<6>(), wnd * predicted.tail<6>(), omega_, p.backup);
      const Eigen::Vector2d fd = 0.5 * (cd.force_n + cd_end.force_n);
      const Eigen::Vector2d fnd = 0.5 * (cnd.force_n + cnd_end.force_n);
      const RotorMechanics::Coordinates qc = q + wd.transpose() * fd + wnd.transpose() * fnd;
      radial_ = resting ? mechanics_.add_input(free, qc) : mechanics_.add_contact_input(free, qc);
      advance_spin(h, 0.5 * (cd.torque_nm + cd_end.torque_nm + cnd.torque_nm + cnd_end.torque_nm));
      forces_.backup_d_n = fd;
      forces_.backup_nd_n = fnd;
      forces_.in_contact = forces_.in_contact || cd.touching || cnd.touching || cd_end.touching || cnd_end.touching;
    }
  } else {
    mechanics_.advance(radial_, q);
    advance_spin(sample_time_s_, 0.0);
    forces_.backup_d_n.setZero();
    forces_.backup_nd_n.setZero();
  }

  // Axial point mass with its bearing and stops.
  const double axial_force = p.axial.current_stiffness_n_per_a * drives_[kAxial].current_a();
  Eigen::Vector2d axial(axial_z_, axial_zdot_);
  if (axial_contact_possible()) {
    for (int k = 0; k < p.simulation.contact_substeps; ++k) {
      const double stop = axial_stop_force(axial(0), axial(1), p.axial.clearance_m,
                                           p.backup.axial_contact_stiffness_n_per_m,
                                           p.backup.axial_contact_damping_n_s_per_m);
      axial = axial_phi_contact_ * axial + axial_gamma_contact_ * (axial_force + stop);
      forces_.axial_stop_n = stop;
    }
  } else {
    axial = axial_phi_ * axial + axial_gamma_ * axial_force;
    forces_.axial_stop_n = 0.0;
  }
  axial_z_ = axial(0);
  axial_zdot_ = axial(1);
}

void DigitalTwin::latch_inputs() {
  const auto& p = parameters_;
  for (std::size_t k = 0; k < bus::kDriveCount; ++k) {
    const DriveModel& d = drives_[k];
    auto& in = inputs_.drives[k];
    in.statusword = d.statusword();
    in.error_code = d.error_code();
    const double sigma = d.parameters().current_noise_a;
    const double noise_a = sigma * noise_.gaussian();
    const double noise_b = sigma * noise_.gaussian();
    in.current_a_ma = round_to_int32((d.current_a() + noise_a) * 1e3);
    in.current_b_ma = k == kAxial ? 0 : round_to_int32((d.current_b() + noise_b) * 1e3);
  }
  const auto coords = radial_.head<6>();
  const Eigen::Vector2d sd = mechanics_.sensor_d() * coords;
  const Eigen::Vector2d snd = mechanics_.sensor_nd() * coords;
  const std::complex<double> rotation = rotation_at(theta_);
  const std::complex<double> rotation2 = mul(rotation, rotation);
  const std::complex<double> runout_d = mul(runout_[0], rotation) + mul(runout_[2], rotation2);
  const std::complex<double> runout_nd = mul(runout_[1], rotation) + mul(runout_[3], rotation2);
  const double values[bus::kPositionChannelCount] = {
      sd.x() + runout_d.real() + p.sensors.zero_offset_x_d_m, sd.y() + runout_d.imag() + p.sensors.zero_offset_y_d_m,
      snd.x() + runout_nd.real() + p.sensors.zero_offset_x_nd_m, snd.y() + runout_nd.imag() + p.sensors.zero_offset_y_nd_m,
      axial_z_};
  const double lsb = p.sensors.lsb_m;
  for (std::size_t c = 0; c < bus::kPositionChannelCount; ++c) {
    const double sigma = c == 4 ? p.sensors.axial_noise_m : p.sensors.radial_noise_m;
    double v = values[c] + sigma * noise_.gaussian();
    if (lsb > 0.0) v = round_to_int32(v / lsb) * lsb;
    inputs_.sensors.position_nm[c] = round_to_int32(v * 1e9);
  }
  inputs_.sensors.encoder_counts = bus::radians_to_encoder_counts(theta_);
  inputs_.sensors.status = sensor_invalid_mask_;
}

TwinTrueState DigitalTwin::true_state() const {
  TwinTrueState s;
  s.q = radial_.segment<4>(0);
  s.bending = radial_.segment<2>(4);
  s.q_dot = radial_.segment<4>(6);
  s.bending_dot = radial_.segment<2>(10);
  s.axial_position_m = axial_z_;
  s.axial_velocity_m_s = axial_zdot_;
  s.angle_rad = theta_;
  s.speed_rad_s = omega_;
  for (std::size_t k = 0; k < bus::kDriveCount; ++k) {
    s.current_a_a[k] = drives_[k].current_a();
    s.current_b_a[k] = drives_[k].current_b();
  }
  return s;
}

void DigitalTwin::set_true_state(const TwinTrueState& s) {
  radial_.segment<4>(0) = s.q;
  radial_.segment<2>(4) = s.bending;
  radial_.segment<4>(6) = s.q_dot;
  radial_.segment<2>(10) = s.bending_dot;
  axial_z_ = s.axial_position_m;
  axial_zdot_ = s.axial_velocity_m_s;
  theta_ = s.angle_rad;
  omega_ = s.speed_rad_s;
  for (std::size_t k = 0; k < bus::kDriveCount; ++k) drives_[k].set_currents(s.current_a_a[k], s.current_b_a[k]);
  mechanics_.prepare(omega_);
  latch_inputs();
}

int DigitalTwin::linear_state_size() const {
  return RotorMechanics::kStates + drives_[kLevD].linear_state_size() + drives_[kLevNd].linear_state_size();
}

void DigitalTwin::pack_linear_state(Eigen::VectorXd& x) const {
  x.resize(linear_state_size());
  x.head<RotorMechanics::kStates>() = radial_;
  drives_[kLevD].pack_linear_state(x.data() + RotorMechanics::kStates);
  drives_[kLevNd].pack_linear_state(x.data() + RotorMechanics::kStates + drives_[kLevD].linear_state_size());
}

void DigitalTwin::unpack_linear_state(const Eigen::VectorXd& x) {
  radial_ = x.head<RotorMechanics::kStates>();
  drives_[kLevD].unpack_linear_state(x.data() + RotorMechanics::kStates);
  drives_[kLevNd].unpack_linear_state(x.data() + RotorMechanics::kStates + drives_[kLevD].linear_state_size());
}

DigitalTwin DigitalTwin::linearisation_base() const {
  RigSimParameters lp = parameters_;
  lp.rotor.gravity_m_per_s2 = 0.0;
  lp.unbalance = UnbalanceParameters{};
  lp.simulation.start_on_backup_bearings = false;
  DigitalTwin base(lp);
  base.clamped_ = true;
  bus::ProcessOutputs out{};
  for (std::uint16_t cw : {bus::controlword::shutdown, bus::controlword::switch_on, bus::controlword::enable_operation}) {
    out.drives[kLevD].controlword = cw;
    out.drives[kLevNd].controlword = cw;
    out.drives[kAxial].controlword = cw;
    base.apply_outputs(out);
    base.step();
  }
  base.clamped_ = false;
  base.theta_ = 0.0;
  base.omega_ = 0.0;
  base.axial_z_ = base.axial_zdot_ = 0.0;
  base.mechanics_.prepare(0.0);
  return base;
}

LinearisedPlant DigitalTwin::linearised_plant() const {
  // Φ and Γ are read off the linear one-cycle map column by column.
  const RigSimParameters& lp = parameters_;
  DigitalTwin base = linearisation_base();
  const int n = base.linear_state_size();
  Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  base.unpack_linear_state(zero);

  LinearisedPlant plant;
  plant.sample_time_s = lp.simulation.cycle_time_s;
  plant.phi.resize(n, n);
  plant.gamma.resize(n, 4);
  plant.c = Eigen::MatrixXd::Zero(4, n);
  constexpr double state_step = 1e-7;
  Eigen::VectorXd x(n);
  for (int j = 0; j < n; ++j) {
    DigitalTwin t = base;
    Eigen::VectorXd e = zero;
    e(j) = state_step;
    t.unpack_linear_state(e);
    t.step();
    t.pack_linear_state(x);
    plant.phi.col(j) = x / state_step;
  }
  constexpr double input_step_a = 1.0;
  const std::size_t lev[2] = {kLevD, kLevNd};
  for (int j = 0; j < 4; ++j) {
    DigitalTwin t = base;
    const std::size_t drive = lev[j / 2];
    t.drives_[drive].set_command(bus::controlword::enable_operation, j % 2 == 0 ? input_step_a : 0.0,
                                 j % 2 == 1 ? input_step_a : 0.0);
    t.step();
    t.pack_linear_state(x);
    plant.gamma.col(j) = x / input_step_a;
  }
  plant.c.block<2, 6>(0, 0) = mechanics_.sensor_d();
  plant.c.block<2, 6>(2, 0) = mechanics_.sensor_nd();
  return plant;
}

std::vector<Eigen::Matrix4cd> DigitalTwin::linearised_plant_frf(const std::vector<double>& frequencies_hz) const {
  const LinearisedPlant plant = linearised_plant();
  const Eigen::Index n = plant.phi.rows();
  std::vector<Eigen::Matrix4cd> result;
  result.reserve(frequencies_hz.size());
  const Eigen::MatrixXcd phi = plant.phi.cast<std::complex<double>>();
  const Eigen::MatrixXcd gamma = plant.gamma.cast<std::complex<double>>();
  const Eigen::MatrixXcd c = plant.c.cast<std::complex<double>>();
  for (double f : frequencies_hz) {
    const std::complex<double> z = std::polar(1.0, 2.0 * std::numbers::pi * f * plant.sample_time_s);
    const Eigen::MatrixXcd m = z * Eigen::MatrixXcd::Identity(n, n) - phi;
    result.emplace_back(c * m.partialPivLu().solve(gamma));
  }
  return result;
}

std::vector<std::complex<double>> DigitalTwin::linearised_axial_frf(const std::vector<double>& frequencies_hz) const {
  DigitalTwin base = linearisation_base();
  DriveModel& drive = base.drives_[kAxial];
  const int n = 2 + drive.linear_state_size();  // [z, ż, axial drive states]
  std::vector<double> state(static_cast<std::size_t>(n), 0.0);
  auto unpack = [&](DigitalTwin& t, const std::vector<double>& x) {
    t.axial_z_ = x[0];
    t.axial_zdot_ = x[1];
    t.drives_[kAxial].unpack_linear_state(x.data() + 2);
  };
  auto pack = [&](const DigitalTwin& t, std::vector<double>& x) {
    x[0] = t.axial_z_;
    x[1] = t.axial_zdot_;
    t.drives_[kAxial].pack_linear_state(x.data() + 2);
  };
  unpack(base, state);
  // Small enough to stay far from the axial stops (no contact force), large enough for rounding.
  constexpr double state_step = 1e-7;
  Eigen::MatrixXd phi(n, n);
  Eigen::VectorXd gamma(n);
  std::vector<double> x(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    DigitalTwin t = base;
    std::vector<double> e(static_cast<std::size_t>(n), 0.0);
    e[static_cast<std::size_t>(j)] = state_step;
    unpack(t, e);
    t.step();
    pack(t, x);
    for (int i = 0; i < n; ++i) phi(i, j) = x[static_cast<std::size_t>(i)] / state_step;
  }
  constexpr double input_step_a = 1e-3;
  {
    DigitalTwin t = base;
    t.drives_[kAxial].set_command(bus::controlword::enable_operation, input_step_a, 0.0);
    t.step();
    pack(t, x);
    for (int i = 0; i < n; ++i) gamma(i) = x[static_cast<std::size_t>(i)] / input_step_a;
  }
  Eigen::RowVectorXcd c = Eigen::RowVectorXcd::Zero(n);
  c(0) = 1.0;  // the axial sensor reads z
  std::vector<std::complex<double>> result;
  result.reserve(frequencies_hz.size());
  const Eigen::MatrixXcd phi_c = phi.cast<std::complex<double>>();
  const Eigen::VectorXcd gamma_c = gamma.cast<std::complex<double>>();
  for (double f : frequencies_hz) {
    const std::complex<double> z = std::polar(1.0, 2.0 * std::numbers::pi * f * parameters_.simulation.cycle_time_s);
    const Eigen::MatrixXcd m = z * Eigen::MatrixXcd::Identity(n, n) - phi_c;
    result.push_back((c * m.partialPivLu().solve(gamma_c))(0));
  }
  return result;
}

}  // namespace rt::twin
