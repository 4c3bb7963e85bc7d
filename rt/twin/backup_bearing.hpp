#pragma once
/// @file
/// Penalty contact of the rotor with a backup (touch-down) bearing ring and with the axial stops.
///
/// Radial, at one backup plane with rotor displacement r⃗ and velocity v⃗ (m, m/s):
///   δ = |r⃗| − C,  n = r⃗/|r⃗|,  δ̇ = n·v⃗,  F_n = max(0, k_c·δ + c_c·δ̇)  when δ > 0
///   t = (−n_y, n_x),  v_rel = t·v⃗ + Ω·R  (surface slip speed),  F_t = −μ·F_n·tanh(v_rel / v_ref)
///   force on the rotor F = −F_n·n + F_t·t,  spin torque T = R·F_t  (N·m about +z)
/// The damping term acts on the penetration rate only (not on |v|), so sliding along the ring
/// is not damped radially.

#include <Eigen/Core>

#include "rt/twin/rig_sim_parameters.hpp"

namespace rt::twin {

struct RadialContact {
  Eigen::Vector2d force_n = Eigen::Vector2d::Zero();  ///< on the rotor, xy
  double normal_force_n = 0.0;
  double torque_nm = 0.0;                             ///< about the spin axis
  bool touching = false;
};

RadialContact radial_contact(const Eigen::Vector2d& position_m, const Eigen::Vector2d& velocity_m_s,
                             double omega_rad_s, const BackupBearingParameters& p);

/// Axial stops at ±C_ax: F = −sign(z)·max(0, k·(|z| − C) + c·ż·sign(z)).
double axial_stop_force(double z_m, double z_velocity_m_s, double clearance_m, double stiffness_n_per_m,
                        double damping_n_s_per_m);

}  // namespace rt::twin
