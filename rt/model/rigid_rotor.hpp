#pragma once
/// @file
/// Rigid rotor on two radial bearings, paper eqs (3)-(7).
///
///   M q̈ + Ω G q̇ = F_q,  q = [x, y, α_x, α_y]                                     (3)
///   q_b = T_b q,  q_s = T_s q                                                      (4)
///     T_b = [1 0 0 −a; 0 1 −a 0; 1 0 0 b; 0 1 b 0],  T_s likewise with c, d
///     i.e. x(z) = x + z·α_y and y(z) = y + z·α_x along the axis (sign convention, tested)
///   F_b = K_x q_b + K_i i                                                         (5)
///   M_b q̈_b + Ω G_b q̇_b = K_x q_b + K_i i,  M_b = T_b⁻ᵀ M T_b⁻¹, G_b = T_b⁻ᵀ G T_b⁻¹   (6)
///   A_r = [0 I; M_b⁻¹K_x −Ω M_b⁻¹G_b],  B_r = [0; M_b⁻¹K_i],  C_r = [T_s T_b⁻¹ 0]   (7)
///
/// Bearing forces map to generalised forces by virtual work, F_q = T_bᵀ F_b. G is the gyroscopic
/// matrix of the spinning rotor in these coordinates: G = J_p·[0 0 0 0; 0 0 0 0; 0 0 0 1; 0 0 −1 0]
/// (skew-symmetric; for Ω = 0 the paper's model (6) is recovered exactly).
/// State order of A_r: [q_b (4); q̇_b (4)]; input: [i_x D, i_y D, i_x ND, i_y ND] in A;
/// output: [x_D, y_D, x_ND, y_ND] at the sensors in m.

#include <Eigen/Core>

#include "rt/model/machine_parameters.hpp"

namespace rt::model {

struct RigidRotorModel {
  Eigen::Matrix4d mass_matrix;           ///< M = diag(m, m, J, J)   [kg, kg, kg m², kg m²]
  Eigen::Matrix4d gyroscopic_matrix;     ///< G (kg m²), multiply by Ω (rad/s)
  Eigen::Matrix4d bearing_transform;     ///< T_b
  Eigen::Matrix4d sensor_transform;      ///< T_s
  Eigen::Matrix4d bearing_mass_matrix;   ///< M_b
  Eigen::Matrix4d position_stiffness;    ///< K_x·I (N/m)
  Eigen::Matrix4d current_stiffness;     ///< K_i·I (N/A)
  double speed_rad_s = 0.0;              ///< Ω used for A_r
  Eigen::Matrix<double, 8, 8> a;         ///< A_r
  Eigen::Matrix<double, 8, 4> b;         ///< B_r
  Eigen::Matrix<double, 4, 8> c;         ///< C_r
};

/// Builds eqs (3)-(7). `speed_rad_s` = Ω (0 for the paper's standstill model).
/// Throws std::invalid_argument naming the field if the parameters fail validation.
RigidRotorModel build_rigid_rotor(const MachineParameters& parameters, double speed_rad_s = 0.0);

}  // namespace rt::model
