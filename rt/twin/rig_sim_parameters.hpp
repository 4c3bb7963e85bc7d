#pragma once
/// @file
/// The digital twin's "true" rig, in SI units. Filled from config/rig-sim.json by the `cfg`
/// loader (config/loader/rig_sim_config.hpp), which validates every field and names the key.
///
/// The member defaults are the paper's Table 1 nominal values (with the same assumptions as
/// config/machine.json) so a test can build a twin without a file; the rig truth lives in
/// config/rig-sim.json and deliberately differs from machine.json by a few percent.
///
/// Axial positions along the rotor are signed coordinates z (m) from the centre of mass:
/// the D end is at negative z, the ND end at positive z (D bearing at −a, sensor at −c; docs/twin.md, "Coordinates").

#include <cstdint>

namespace rt::twin {

/// Rigid-body data and where things sit along the rotor.
struct RotorParameters {
  double mass_kg = 11.65;                   ///< m
  double transverse_inertia_kgm2 = 0.232;   ///< J_t about a transverse axis through the CoM
  double polar_inertia_kgm2 = 7.5e-3;       ///< J_p about the spin axis
  double bearing_d_z_m = -0.1075;           ///< D-end bearingless motor (force centre), z = −a
  double bearing_nd_z_m = 0.1075;           ///< ND-end bearingless motor, z = +b
  double sensor_d_z_m = -0.211;             ///< D-end radial sensor plane, z = −c
  double sensor_nd_z_m = 0.211;             ///< ND-end radial sensor plane, z = +d
  double backup_d_z_m = -0.18;              ///< D-end backup bearing plane
  double backup_nd_z_m = 0.18;              ///< ND-end backup bearing plane
  double gravity_m_per_s2 = 9.81;           ///< g along −y
};

/// First bending mode, identical in the x–z and y–z planes (modal superposition):
/// η̈ + 2ζω_f η̇ + ω_f² η = Σ φ(z_k)·F_k, displacement at z: x(z) = x + z·α_y + φ(z)·η_x.
/// φ is mass-normalised (∫ρAφ² dz = 1, unit 1/√kg), so the modal mass is 1.
struct BendingModeParameters {
  double frequency_hz = 600.0;     ///< ω_f / 2π of the free-free mode (without magnetic stiffness)
  double damping_ratio = 0.007;    ///< ζ
  double shape_bearing_d = -0.1129; ///< φ(z_bearing_d), 1/√kg (free-free uniform beam, L = 0.48 m, m = 11.65 kg)
  double shape_bearing_nd = -0.1129;
  double shape_sensor_d = 0.4216;   ///< φ(z_sensor_d), opposite sign to the bearing: non-collocated
  double shape_sensor_nd = 0.4216;
  double shape_backup_d = 0.2482;
  double shape_backup_nd = 0.2482;
};

/// One bearingless motor's suspension force, linearised (paper eq. 5), per axis:
/// F = K_x·q_b + K_i·i (rotated into xy by the force convention of DigitalTwin).
struct BearingParameters {
  double position_stiffness_n_per_m = 672e3;  ///< K_x (negative stiffness, entered positive)
  double current_stiffness_n_per_a = 29.0;    ///< K_i
};

/// One drive: inner PI current loop in dq (eq. 9 winding), delay, limits.
/// The PI is tuned by pole-zero cancellation on the *tuning* R, L: K_p = ω_bw·L_tune,
/// K_i = ω_bw·R_tune, so with the true winding equal to the tuning values the loop is ω_bw/(s+ω_bw)
/// plus the computation/PWM delay.
struct DriveParameters {
  double winding_resistance_ohm = 0.27;     ///< true R of the winding
  double winding_inductance_h = 3.27e-3;    ///< true L (L_d = L_q)
  double tuning_resistance_ohm = 0.27;      ///< R the drive's PI was tuned with
  double tuning_inductance_h = 3.27e-3;     ///< L the drive's PI was tuned with
  double current_loop_bandwidth_hz = 1000.0;///< ω_bw / 2π of the PI design
  double current_sample_time_s = 25e-6;     ///< current-controller period (must divide the cycle)
  int delay_samples = 1;                    ///< computation delay: voltage applied this many samples late (1..4)
  double current_limit_a = 10.0;            ///< |i_ref| vector limit
  double voltage_limit_v = 300.0;           ///< |u| vector limit (U_dc/√3)
  double overcurrent_trip_a = 14.0;         ///< |i| above this → drive fault 0x2310
  double current_noise_a = 0.005;           ///< std of the reported (measured) current noise
  double pm_flux_linkage_wb = 0.0;          ///< ψ_pm seen by this winding (torque drives; 0 for levitation/axial)
};

/// Torque production and its coupling into the levitation force of the same motor.
/// Torque T = 1.5·p·ψ_pm·i_q (amplitude-invariant dq). The suspension force scales with the main
/// flux: F = K_i·i_s·e^{jθ_e}·(ψ_pm + κ·L_t·(i_td + j·i_tq))/ψ_pm, i.e. the torque current tilts
/// (i_tq) and scales (i_td) the force; κ = cross_coupling_factor (1 = physical, 0 = off).
struct MotorParameters {
  int pole_pairs = 2;                          ///< p: θ_e = p·θ_m for the dq frames and the force convention
  double cross_coupling_factor_d = 1.0;        ///< κ at the D end
  double cross_coupling_factor_nd = 1.0;       ///< κ at the ND end
  double viscous_friction_nm_s_per_rad = 2e-5; ///< windage while levitated
  double coulomb_friction_nm = 0.0;            ///< residual drag (eddy currents etc.)
};

/// Axial magnetic bearing and the rotor as a point mass along z: m z̈ = K_x z + K_i i + F_stop.
struct AxialParameters {
  double position_stiffness_n_per_m = 1.5e5;  ///< K_x,ax (negative stiffness, entered positive)
  double current_stiffness_n_per_a = 40.0;    ///< K_i,ax
  double clearance_m = 0.3e-3;                ///< axial backup stop at ±clearance
  double initial_position_m = -0.3e-3;        ///< resting axial position at start (on a stop)
};

/// Backup (touch-down) bearings: penalty contact of the rotor surface with a ring of radius
/// `radial_clearance_m`. F_n = max(0, k_c·δ + c_c·δ̇), friction F_t = −μ·F_n·tanh(v_rel / v_ref).
struct BackupBearingParameters {
  double radial_clearance_m = 0.3e-3;        ///< C_min
  double contact_stiffness_n_per_m = 5e7;    ///< k_c
  double contact_damping_n_s_per_m = 5e3;    ///< c_c
  double friction_coefficient = 0.2;         ///< μ
  double friction_reference_speed_m_per_s = 0.01;  ///< v_ref of the tanh regularisation
  double rotor_radius_m = 0.0165;            ///< R at the contact (shaft radius)
  double axial_contact_stiffness_n_per_m = 5e7;
  double axial_contact_damping_n_s_per_m = 5e3;
};

/// Position sensors: noise, runout of the sensor target, quantisation, and the encoder.
struct SensorParameters {
  double radial_noise_m = 0.2e-6;      ///< std of each radial channel (≈Gaussian, seeded)
  double axial_noise_m = 0.2e-6;
  double lsb_m = 15e-9;                ///< ADC step before the nm integer on the wire
  double runout_1x_d_m = 0.0;          ///< 1× runout amplitude of the D target (circular, rotates with θ)
  double runout_1x_d_phase_rad = 0.0;
  double runout_1x_nd_m = 0.0;
  double runout_1x_nd_phase_rad = 0.0;
  double runout_2x_d_m = 0.0;          ///< 2× (ovality) amplitude
  double runout_2x_d_phase_rad = 0.0;
  double runout_2x_nd_m = 0.0;
  double runout_2x_nd_phase_rad = 0.0;
  /// What each radial sensor reads with the rotor at the magnetic centre (the twin's origin, where the
  /// PM pull vanishes): the sensor zero is set mechanically, not magnetically. A loop that holds the
  /// reading at 0 keeps the rotor −offset from the centre, where K_x·offset adds to the static load.
  double zero_offset_x_d_m = 0.0;
  double zero_offset_y_d_m = 0.0;
  double zero_offset_x_nd_m = 0.0;
  double zero_offset_y_nd_m = 0.0;
};

/// Mass unbalance in the two bearing planes: F = U·Ω²·e^{j(θ+φ)} (kg·m).
struct UnbalanceParameters {
  double d_kg_m = 0.0;
  double d_phase_rad = 0.0;
  double nd_kg_m = 0.0;
  double nd_phase_rad = 0.0;
};

/// Integration settings.
struct SimulationParameters {
  double cycle_time_s = 50e-6;               ///< one twin step = one bus cycle
  int contact_substeps = 10;                 ///< mechanical micro-steps per current sample during contact
  double gyro_refresh_rad_per_s = 0.5;       ///< recompute e^{A(Ω)h} when Ω moved this far
  std::uint64_t seed = 1;                    ///< noise seed (same seed → bit-identical run)
  bool start_on_backup_bearings = true;      ///< rotor resting at y = −clearance at start
};

/// Everything the twin needs.
struct RigSimParameters {
  RotorParameters rotor;
  BendingModeParameters bending;
  BearingParameters bearing_d;
  BearingParameters bearing_nd;
  DriveParameters levitation_drive;          ///< both levitation drives
  DriveParameters torque_drive{0.35, 1.2e-3, 0.35, 1.2e-3, 1000.0, 25e-6, 1, 20.0, 300.0, 28.0, 0.005, 0.03};
  DriveParameters axial_drive{0.5, 5e-3, 0.5, 5e-3, 800.0, 25e-6, 1, 10.0, 300.0, 14.0, 0.005, 0.0};
  MotorParameters motor;
  AxialParameters axial;
  BackupBearingParameters backup;
  SensorParameters sensors;
  UnbalanceParameters unbalance;
  SimulationParameters simulation;
};

}  // namespace rt::twin
