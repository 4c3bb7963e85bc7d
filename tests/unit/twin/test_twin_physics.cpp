// Physics of the digital twin against closed forms and invariants.
#include <gtest/gtest.h>

#include <numbers>

#include <cmath>
#include <complex>
#include <vector>

// Eigen's eigen solver trips g++ 12's -Wmaybe-uninitialized inside Eigen itself (false positive).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Eigenvalues>
#pragma GCC diagnostic pop

#include "rt/twin/digital_twin.hpp"
#include "tests/unit/twin/twin_test_support.hpp"

using rt::bus::DriveIndex;
using rt::twin::DigitalTwin;
using rt::twin::RigSimParameters;
using rt::twin::RotorMechanics;
using twin_test::enable_drives;
using twin_test::idx;
using twin_test::quiet_parameters;

namespace {

Eigen::Matrix<double, 6, 1> coordinates(const rt::twin::TwinTrueState& s) {
  Eigen::Matrix<double, 6, 1> p;
  p << s.q, s.bending;
  return p;
}
}  // namespace

// Free fall from the centre with the drives off: the rotor lands on both backup bearings and
// rests there with the weight plus the magnets' unbalanced pull (K_x at each bearing) on the rings.
TEST(TwinPhysics, FreeFallSettlesOnBackupBearingsCarryingWeightAndMagneticPull) {
  RigSimParameters p = quiet_parameters();
  p.bearing_d.position_stiffness_n_per_m = 690e3;  // unequal ends on purpose
  p.bearing_nd.position_stiffness_n_per_m = 650e3;
  DigitalTwin twin(p);
  for (int k = 0; k < 4000; ++k) twin.step();  // 0.2 s
  const auto s = twin.true_state();
  const auto c = coordinates(s);
  const RotorMechanics mech(p, 25e-6, 2.5e-6);
  const Eigen::Vector2d at_backup_d = mech.backup_d() * c;
  const Eigen::Vector2d at_backup_nd = mech.backup_nd() * c;
  const double clearance = p.backup.radial_clearance_m;
  // Resting just inside the rings (penetration = load / k_c, a few µm), on the bottom.
  EXPECT_LT(at_backup_d.y(), -clearance);
  EXPECT_GT(at_backup_d.y(), -clearance - 20e-6);
  EXPECT_LT(at_backup_nd.y(), -clearance);
  EXPECT_GT(at_backup_nd.y(), -clearance - 20e-6);
  EXPECT_NEAR(at_backup_d.x(), 0.0, 1e-9);
  EXPECT_LT(s.q_dot.norm(), 1e-5);
  // Static balance of vertical forces: contact = m·g + Σ K_x,j·|y_b,j|.
  const double y_bearing_d = (mech.bearing_d() * c).y();
  const double y_bearing_nd = (mech.bearing_nd() * c).y();
  const double expected = p.rotor.mass_kg * p.rotor.gravity_m_per_s2 -
                          p.bearing_d.position_stiffness_n_per_m * y_bearing_d -
                          p.bearing_nd.position_stiffness_n_per_m * y_bearing_nd;
  const auto& f = twin.forces();
  EXPECT_TRUE(f.in_contact);
  EXPECT_NEAR(f.backup_d_n.y() + f.backup_nd_n.y(), expected, 1e-3 * expected);
  // And that is about m·g + 2·K_x·C_min ≈ 520 N: the magnets pull much harder than gravity.
  EXPECT_NEAR(expected, 116.9 + (690e3 + 650e3) * clearance, 0.03 * expected);
  // The sensors read about −C_min (nm integers on the wire).
  EXPECT_NEAR(twin.inputs().sensors.position_nm[1] * 1e-9, -clearance, 15e-6);
  EXPECT_NEAR(twin.inputs().sensors.position_nm[3] * 1e-9, -clearance, 15e-6);
}

// The default start: resting on the backup bearings at y = −C_min at both ends.
TEST(TwinPhysics, RunStartsRestingOnTheBackupBearings) {
  RigSimParameters p = quiet_parameters();
  p.simulation.start_on_backup_bearings = true;
  DigitalTwin twin(p);
  EXPECT_EQ(twin.time_s(), 0.0);
  const auto s = twin.true_state();
  EXPECT_NEAR(s.q.y(), -p.backup.radial_clearance_m, 15e-6);
  EXPECT_LT(s.q_dot.norm(), 1e-5);
  EXPECT_NEAR(s.axial_position_m, -p.axial.clearance_m, 10e-6);
}

// Open-loop hold: with i_q = F_j / K_i,j at each end (F_D = m·g·b/(a+b), F_ND = m·g·a/(a+b)) the
// rotor released at the centre balances momentarily (no gravity acceleration).
TEST(TwinPhysics, GravityCurrentBalancesRotorAtCentreMomentarily) {
  RigSimParameters p = quiet_parameters();
  p.bearing_d.current_stiffness_n_per_a = 28.3;  // true K_i off nominal: the hold must use the truth
  p.bearing_nd.current_stiffness_n_per_a = 29.9;
  DigitalTwin twin(p);
  twin.set_rotor_clamped(true);
  const double a = -p.rotor.bearing_d_z_m, b = p.rotor.bearing_nd_z_m;
  const double weight = p.rotor.mass_kg * p.rotor.gravity_m_per_s2;
  const double i_d_end = weight * b / (a + b) / p.bearing_d.current_stiffness_n_per_a;
  const double i_nd_end = weight * a / (a + b) / p.bearing_nd.current_stiffness_n_per_a;
  EXPECT_NEAR(i_d_end, 11.65 * 9.81 / 2 / 28.3, 1e-9);
  rt::bus::ProcessOutputs out{};
  out.drives[idx(DriveIndex::levitation_d)].current_ref_b_ma = rt::bus::amps_to_milliamps(i_d_end);
  out.drives[idx(DriveIndex::levitation_nd)].current_ref_b_ma = rt::bus::amps_to_milliamps(i_nd_end);
  enable_drives(twin, {DriveIndex::levitation_d, DriveIndex::levitation_nd}, out);
  for (int k = 0; k < 200; ++k) twin.step();  // 10 ms: currents settled
  const auto& f = twin.forces();
  EXPECT_NEAR(f.bearing_d_n.y() + f.bearing_nd_n.y(), weight, 2e-3 * weight);
  EXPECT_NEAR(f.bearing_d_n.x(), 0.0, 1e-6);
  EXPECT_NEAR(twin.inputs().drives[idx(DriveIndex::levitation_d)].current_b_ma * 1e-3, i_d_end, 2e-3);
  twin.set_rotor_clamped(false);
  for (int k = 0; k < 10; ++k) twin.step();  // 0.5 ms released
  const double free_fall = 0.5 * p.rotor.gravity_m_per_s2 * 0.5e-3 * 0.5e-3;  // 1.2 µm
  EXPECT_LT(std::abs(twin.true_state().q.y()), 0.03 * free_fall);
  EXPECT_LT(std::abs(twin.true_state().q(2)), 1e-7);
}

// The dq → xy force convention: F_x + jF_y = K_i·(i_d + j·i_q)·e^{jθ_e}, θ_e = p·θ_m.
TEST(TwinPhysics, ForceConventionRotatesWithElectricalAngle) {
  RigSimParameters p = quiet_parameters();
  p.rotor.gravity_m_per_s2 = 0.0;
  p.motor.viscous_friction_nm_s_per_rad = 0.0;
  for (double theta_m : {0.0, 0.3, std::numbers::pi / (2.0 * p.motor.pole_pairs), 2.0}) {
    DigitalTwin twin(p);
    twin.set_rotor_clamped(true);
    auto s = twin.true_state();
    s.angle_rad = theta_m;
    s.speed_rad_s = 0.0;
    twin.set_true_state(s);
    rt::bus::ProcessOutputs out{};
    out.drives[idx(DriveIndex::levitation_d)].current_ref_a_ma = 2000;  // i_d = 2 A
    out.drives[idx(DriveIndex::levitation_nd)].current_ref_b_ma = 1000; // i_q = 1 A
    enable_drives(twin, {DriveIndex::levitation_d, DriveIndex::levitation_nd}, out);
    for (int k = 0; k < 200; ++k) twin.step();
    const std::complex<double> rot = std::polar(1.0, p.motor.pole_pairs * theta_m);
    const std::complex<double> fd = p.bearing_d.current_stiffness_n_per_a * std::complex<double>(2.0, 0.0) * rot;
    const std::complex<double> fnd = p.bearing_nd.current_stiffness_n_per_a * std::complex<double>(0.0, 1.0) * rot;
    const auto& f = twin.forces();
    EXPECT_NEAR(f.bearing_d_n.x(), fd.real(), 0.02) << theta_m;
    EXPECT_NEAR(f.bearing_d_n.y(), fd.imag(), 0.02) << theta_m;
    EXPECT_NEAR(f.bearing_nd_n.x(), fnd.real(), 0.02) << theta_m;
    EXPECT_NEAR(f.bearing_nd_n.y(), fnd.imag(), 0.02) << theta_m;
  }
}

// Torque-winding cross-coupling tilts the D-end force by atan(κ·L_t·i_tq/ψ) and leaves ND alone.
TEST(TwinPhysics, TorqueCurrentTiltsDriveEndLevitationForce) {
  RigSimParameters p = quiet_parameters();
  p.rotor.gravity_m_per_s2 = 0.0;
  DigitalTwin twin(p);
  twin.set_rotor_clamped(true);
  rt::bus::ProcessOutputs out{};
  out.drives[idx(DriveIndex::levitation_d)].current_ref_a_ma = 2000;
  out.drives[idx(DriveIndex::levitation_nd)].current_ref_a_ma = 2000;
  out.drives[idx(DriveIndex::torque_d)].current_ref_b_ma = 5000;
  enable_drives(twin, {DriveIndex::levitation_d, DriveIndex::levitation_nd, DriveIndex::torque_d}, out);
  // Keep the rotor from spinning up noticeably: 0.5 ms only, then read the force.
  for (int k = 0; k < 60; ++k) twin.step();
  const double i_tq = twin.true_state().current_b_a[idx(DriveIndex::torque_d)];
  EXPECT_NEAR(i_tq, 5.0, 0.05);
  const double theta_e = p.motor.pole_pairs * twin.true_state().angle_rad;
  const double tilt = std::atan2(p.torque_drive.winding_inductance_h * i_tq, p.torque_drive.pm_flux_linkage_wb);
  const auto& f = twin.forces();
  EXPECT_NEAR(std::atan2(f.bearing_d_n.y(), f.bearing_d_n.x()), theta_e + tilt, 2e-3);
  EXPECT_NEAR(std::atan2(f.bearing_nd_n.y(), f.bearing_nd_n.x()), theta_e, 2e-3);
  // Motor torque T = 1.5·p·ψ·i_q.
  EXPECT_NEAR(f.motor_torque_nm, 1.5 * p.motor.pole_pairs * p.torque_drive.pm_flux_linkage_wb * i_tq, 1e-6);
}

// Current-loop step: the PI tuned by pole-zero cancellation on L̂, R̂ makes the loop ω'/s with
// ω' = ω_bw·L̂/L, i.e. a first-order response with time constant 1/ω'. The sampled loop with its
// one-sample computation delay stays within ~8 % of that (measured: 147 µs vs 159 µs at 1 kHz).
TEST(TwinPhysics, CurrentLoopStepMatchesDesignBandwidth) {
  for (double inductance_ratio : {1.0, 1.08}) {
    RigSimParameters p = quiet_parameters();
    p.simulation.cycle_time_s = p.levitation_drive.current_sample_time_s;  // one step = one sample
    p.levitation_drive.winding_inductance_h *= inductance_ratio;
    DigitalTwin twin(p);
    twin.set_rotor_clamped(true);
    rt::bus::ProcessOutputs out{};
    enable_drives(twin, {DriveIndex::levitation_d}, out);
    out.drives[idx(DriveIndex::levitation_d)].current_ref_a_ma = 1000;
    twin.apply_outputs(out);
    std::vector<double> current{0.0};
    for (int k = 0; k < 400; ++k) {
      twin.step();
      current.push_back(twin.true_state().current_a_a[idx(DriveIndex::levitation_d)]);
    }
    const double ts = p.levitation_drive.current_sample_time_s;
    double t63 = -1.0;
    for (std::size_t k = 1; k < current.size(); ++k) {
      if (current[k] >= 0.632 && current[k - 1] < 0.632) {
        t63 = ts * (static_cast<double>(k - 1) + (0.632 - current[k - 1]) / (current[k] - current[k - 1]));
        break;
      }
    }
    const double omega = 2.0 * std::numbers::pi * p.levitation_drive.current_loop_bandwidth_hz / inductance_ratio;
    const double expected = 1.0 / omega;
    EXPECT_NEAR(t63, expected, 0.12 * expected) << inductance_ratio;
    double peak = 0.0;
    for (double i : current) peak = std::max(peak, i);
    EXPECT_LT(peak, 1.05);
    EXPECT_NEAR(current.back(), 1.0, 1e-3);
  }
}

// The bending mode seen in the twin's own linearised FRF (current reference → sensor) sits at the
// configured frequency (less the tiny magnetic softening Σ K_x φ_b²) with the configured damping.
TEST(TwinPhysics, BendingModeFrequencyInLinearisedFrf) {
  RigSimParameters p = quiet_parameters();
  p.bending.frequency_hz = 612.0;
  p.bending.damping_ratio = 0.008;
  DigitalTwin twin(p);
  std::vector<double> f;
  for (double x = 560.0; x <= 660.0; x += 0.25) f.push_back(x);
  const auto h = twin.linearised_plant_frf(f);
  // y_D sensor ← i_q D (input 1, output 1).
  std::size_t peak = 0;
  for (std::size_t k = 1; k < f.size(); ++k)
    if (std::abs(h[k](1, 1)) > std::abs(h[peak](1, 1))) peak = k;
  const double softening = p.bearing_d.position_stiffness_n_per_m * p.bending.shape_bearing_d * p.bending.shape_bearing_d +
                           p.bearing_nd.position_stiffness_n_per_m * p.bending.shape_bearing_nd * p.bending.shape_bearing_nd;
  const double omega_f = 2.0 * std::numbers::pi * p.bending.frequency_hz;
  const double expected_hz = std::sqrt(omega_f * omega_f - softening) / (2.0 * std::numbers::pi);
  EXPECT_NEAR(f[peak], expected_hz, 1.0);
  EXPECT_NEAR(f[peak], p.bending.frequency_hz, 0.005 * p.bending.frequency_hz);
  // Half-power bandwidth of the resonant part: Δf ≈ 2ζf.
  const double half = std::abs(h[peak](1, 1)) / std::sqrt(2.0);
  std::size_t lo = peak, hi = peak;
  while (lo > 0 && std::abs(h[lo](1, 1)) > half) --lo;
  while (hi + 1 < f.size() && std::abs(h[hi](1, 1)) > half) ++hi;
  const double zeta = (f[hi] - f[lo]) / (2.0 * f[peak]);
  EXPECT_NEAR(zeta, p.bending.damping_ratio, 0.35 * p.bending.damping_ratio);
  // At θ = 0 the x and y planes decouple: no y response to an x current.
  EXPECT_LT(std::abs(h[peak](1, 0)), 1e-9 * std::abs(h[peak](1, 1)));
  // Low frequency: the negative-stiffness rigid plant has a real, finite DC-like gain sign: pushing
  // up (i_q > 0) moves y up at the same end.
  const auto h_low = twin.linearised_plant_frf({5.0});
  EXPECT_LT(h_low[0](1, 1).real(), 0.0);  // unstable rigid plant: −K_i/(K_x − m ω²) < 0 below 54 Hz
}

// Gyroscopics: the conical pair of the symmetric rotor obeys J_t s² ∓ j·J_pΩ·s − k_θ = 0.
TEST(TwinPhysics, GyroscopicSplitOfConicalModesMatchesClosedForm) {
  RigSimParameters p = quiet_parameters();
  DigitalTwin twin(p);
  const double jt = p.rotor.transverse_inertia_kgm2, jp = p.rotor.polar_inertia_kgm2;
  const double a = p.rotor.bearing_nd_z_m;
  const double k_theta = 2.0 * p.bearing_d.position_stiffness_n_per_m * a * a;
  for (double omega : {0.0, 1000.0, 3141.6}) {
    Eigen::EigenSolver<Eigen::Matrix<double, 12, 12>> es(twin.radial_system_matrix(omega));
    const auto ev = es.eigenvalues();
    for (double sign : {1.0, -1.0}) {
      const std::complex<double> b(0.0, -sign * jp * omega);  // J_t s² + b s − k_θ = 0
      const std::complex<double> disc = std::sqrt(b * b + 4.0 * jt * k_theta);
      for (const std::complex<double> root : {(-b + disc) / (2.0 * jt), (-b - disc) / (2.0 * jt)}) {
        double best = 1e300;
        for (int k = 0; k < ev.size(); ++k) best = std::min(best, std::abs(ev(k) - root));
        EXPECT_LT(best, 1e-6 * std::abs(root)) << "Ω = " << omega << " root " << root;
      }
    }
  }
}

// Forward whirl: a free spinning rotor (no magnetic stiffness, no gravity) nutates at +J_pΩ/J_t,
// turning x → y for Ω > 0.
TEST(TwinPhysics, FreeRotorNutatesForwardAtPolarOverTransverseInertiaTimesSpeed) {
  RigSimParameters p = quiet_parameters();
  p.rotor.gravity_m_per_s2 = 0.0;
  p.bearing_d.position_stiffness_n_per_m = p.bearing_nd.position_stiffness_n_per_m = 0.0;
  p.motor.viscous_friction_nm_s_per_rad = 0.0;
  p.simulation.gyro_refresh_rad_per_s = 1e-3;
  DigitalTwin twin(p);
  auto s = twin.true_state();
  const double omega = 3000.0;
  s.speed_rad_s = omega;
  s.q_dot(3) = 1e-3;  // α̇_y
  twin.set_true_state(s);
  const double expected_rate = p.rotor.polar_inertia_kgm2 * omega / p.rotor.transverse_inertia_kgm2;
  double unwrapped = 0.0, previous = 0.0;
  const int cycles = 2000;
  for (int k = 0; k < cycles; ++k) {
    twin.step();
    const auto t = twin.true_state();
    const double phase = std::atan2(t.q_dot(2), t.q_dot(3));  // angle of (α̇_y, α̇_x) = tip velocity (x, y)
    double d = phase - previous;
    if (d > std::numbers::pi) d -= 2.0 * std::numbers::pi;
    if (d < -std::numbers::pi) d += 2.0 * std::numbers::pi;
    unwrapped += d;
    previous = phase;
  }
  EXPECT_NEAR(unwrapped / (cycles * p.simulation.cycle_time_s), expected_rate, 0.002 * expected_rate);
  EXPECT_NEAR(twin.true_state().speed_rad_s, omega, 1e-9);
}

// Energy: without damping the discrete (exact) flow conserves
// E = ½ṗᵀMṗ + ½ω_f²|η|² − ½ΣK_x|q_b|² even while the unstable rotor diverges; gyroscopic terms do no work.
TEST(TwinPhysics, EnergyIsConservedWithoutDampingIncludingGyroscopics) {
  RigSimParameters p = quiet_parameters();
  p.rotor.gravity_m_per_s2 = 0.0;
  p.bending.damping_ratio = 0.0;
  p.motor.viscous_friction_nm_s_per_rad = 0.0;
  p.bearing_nd.position_stiffness_n_per_m = 640e3;
  DigitalTwin twin(p);
  auto s = twin.true_state();
  s.speed_rad_s = 800.0;
  s.q_dot << 1e-5, -2e-5, 3e-5, 1e-5;
  s.bending_dot << 1e-5, 2e-5;
  twin.set_true_state(s);
  const RotorMechanics mech(p, 25e-6, 2.5e-6);
  const double wf = 2.0 * std::numbers::pi * p.bending.frequency_hz;
  auto energy = [&](const rt::twin::TwinTrueState& t, double& kinetic) {
    const auto c = coordinates(t);
    kinetic = 0.5 * p.rotor.mass_kg * (t.q_dot(0) * t.q_dot(0) + t.q_dot(1) * t.q_dot(1)) +
              0.5 * p.rotor.transverse_inertia_kgm2 * (t.q_dot(2) * t.q_dot(2) + t.q_dot(3) * t.q_dot(3)) +
              0.5 * t.bending_dot.squaredNorm();
    const double modal = 0.5 * wf * wf * t.bending.squaredNorm();
    const double magnetic = 0.5 * p.bearing_d.position_stiffness_n_per_m * (mech.bearing_d() * c).squaredNorm() +
                            0.5 * p.bearing_nd.position_stiffness_n_per_m * (mech.bearing_nd() * c).squaredNorm();
    return kinetic + modal - magnetic;
  };
  double kinetic0 = 0.0;
  const double e0 = energy(twin.true_state(), kinetic0);
  double max_kinetic = kinetic0;
  for (int k = 0; k < 300; ++k) {  // 15 ms: grows ~100×, still inside the clearance
    twin.step();
    double kinetic = 0.0;
    const double e = energy(twin.true_state(), kinetic);
    max_kinetic = std::max(max_kinetic, kinetic);
    ASSERT_NEAR(e, e0, 1e-9 * max_kinetic) << "cycle " << k;
  }
  EXPECT_FALSE(twin.forces().in_contact);
  EXPECT_GT(max_kinetic, 50.0 * kinetic0);  // the test did exercise the unstable growth
}

// A drive trip drops the rotor back onto the backup bearings.
TEST(TwinPhysics, DriveFaultDropsRotorOntoBackupBearings) {
  RigSimParameters p = quiet_parameters();
  DigitalTwin twin(p);
  twin.set_rotor_clamped(true);
  const double i_hold = p.rotor.mass_kg * p.rotor.gravity_m_per_s2 / 2.0 / p.bearing_d.current_stiffness_n_per_a;
  rt::bus::ProcessOutputs out{};
  out.drives[idx(DriveIndex::levitation_d)].current_ref_b_ma = rt::bus::amps_to_milliamps(i_hold);
  out.drives[idx(DriveIndex::levitation_nd)].current_ref_b_ma = rt::bus::amps_to_milliamps(i_hold);
  enable_drives(twin, {DriveIndex::levitation_d, DriveIndex::levitation_nd}, out);
  for (int k = 0; k < 100; ++k) twin.step();
  twin.inject_drive_fault(DriveIndex::levitation_d, 0x7500);
  twin.inject_drive_fault(DriveIndex::levitation_nd, 0x7500);
  twin.set_rotor_clamped(false);
  twin.step();
  twin.step();
  EXPECT_NEAR(twin.true_state().current_b_a[idx(DriveIndex::levitation_d)], 0.0, 1e-12);  // collapsed in < 100 µs
  for (int k = 0; k < 2000; ++k) twin.step();
  EXPECT_NEAR(twin.true_state().q.y(), -p.backup.radial_clearance_m, 20e-6);
  EXPECT_TRUE(twin.forces().in_contact);
}

// Dry friction at the rings brakes a spinning rotor resting on them:
// J_p·Ω̇ ≈ −μ·ΣF_n·R with ΣF_n ≈ m·g + ΣK_x·C_min (slip speed ≫ v_ref, so tanh ≈ 1).
TEST(TwinPhysics, BackupBearingFrictionBrakesTheSpin) {
  RigSimParameters p = quiet_parameters();
  p.simulation.start_on_backup_bearings = true;
  p.motor.viscous_friction_nm_s_per_rad = 0.0;
  DigitalTwin twin(p);
  auto s = twin.true_state();
  const double omega0 = 50.0;
  s.speed_rad_s = omega0;
  twin.set_true_state(s);
  for (int k = 0; k < 20; ++k) twin.step();  // 1 ms
  const double decel = (omega0 - twin.true_state().speed_rad_s) / 1e-3;
  const auto& f = twin.forces();
  const double normal = f.backup_d_n.norm() / std::sqrt(1.0 + p.backup.friction_coefficient * p.backup.friction_coefficient) +
                        f.backup_nd_n.norm() / std::sqrt(1.0 + p.backup.friction_coefficient * p.backup.friction_coefficient);
  const double expected = p.backup.friction_coefficient * normal * p.backup.rotor_radius_m / p.rotor.polar_inertia_kgm2;
  EXPECT_GT(decel, 0.0);
  EXPECT_NEAR(decel, expected, 0.1 * expected);
  EXPECT_NEAR(normal, 11.65 * 9.81 + 2.0 * 672e3 * p.backup.radial_clearance_m, 0.1 * normal);
}

// The stiff contact is resolved: a ten times finer micro-step changes the landing trajectory
// (impact at ~0.1 m/s, bounces of ~45 µm, settling) by well under a micrometre.
TEST(TwinPhysics, LandingTrajectoryConvergesWithContactSubsteps) {
  auto run = [](int substeps) {
    RigSimParameters p = quiet_parameters();
    p.simulation.contact_substeps = substeps;
    DigitalTwin twin(p);
    std::vector<double> y;
    for (int k = 0; k < 600; ++k) {  // 30 ms: fall (~12 ms), impact and bounces
      twin.step();
      y.push_back(twin.true_state().q.y());
    }
    return y;
  };
  const auto coarse = run(10);
  const auto fine = run(100);
  double max_difference = 0.0, min_y = 0.0;
  for (std::size_t k = 0; k < coarse.size(); ++k) {
    max_difference = std::max(max_difference, std::abs(coarse[k] - fine[k]));
    min_y = std::min(min_y, fine[k]);
  }
  EXPECT_LT(min_y, -0.3e-3);             // it did hit the ring
  EXPECT_LT(max_difference, 0.5e-6);     // < 0.2 % of the clearance (first-order scheme: ~4 µm)
}
