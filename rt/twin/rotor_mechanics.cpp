#include "rt/twin/rotor_mechanics.hpp"

#include <cmath>

#include "rt/twin/matrix_exponential.hpp"

namespace rt::twin {

RotorMechanics::RotorMechanics(const RigSimParameters& p, double step_s, double contact_step_s)
    : parameters_(p), step_s_(step_s), contact_step_s_(contact_step_s) {
  const auto& r = p.rotor;
  const auto& b = p.bending;
  bearing_d_ = point_map(r.bearing_d_z_m, b.shape_bearing_d);
  bearing_nd_ = point_map(r.bearing_nd_z_m, b.shape_bearing_nd);
  sensor_d_ = point_map(r.sensor_d_z_m, b.shape_sensor_d);
  sensor_nd_ = point_map(r.sensor_nd_z_m, b.shape_sensor_nd);
  backup_d_ = point_map(r.backup_d_z_m, b.shape_backup_d);
  backup_nd_ = point_map(r.backup_nd_z_m, b.shape_backup_nd);
  omega_cached_ = 0.0;
  discretise(0.0, step_s_, phi_, gamma_);
  contact_valid_ = false;
}

RotorMechanics::PointMap RotorMechanics::point_map(double z, double phi) {
  PointMap w = PointMap::Zero();
  w(0, 0) = 1.0;  // x
  w(0, 3) = z;    // α_y = dx/dz
  w(0, 4) = phi;  // η_x
  w(1, 1) = 1.0;  // y
  w(1, 2) = z;    // α_x = dy/dz
  w(1, 5) = phi;  // η_y
  return w;
}

RotorMechanics::SystemMatrix RotorMechanics::continuous_system(double omega) const {
  const auto& r = parameters_.rotor;
  const auto& b = parameters_.bending;
  Eigen::Matrix<double, 6, 6> stiffness =
      parameters_.bearing_d.position_stiffness_n_per_m * (bearing_d_.transpose() * bearing_d_) +
      parameters_.bearing_nd.position_stiffness_n_per_m * (bearing_nd_.transpose() * bearing_nd_);
  const double omega_f = 2.0 * 3.14159265358979323846 * b.frequency_hz;
  stiffness(4, 4) -= omega_f * omega_f;
  stiffness(5, 5) -= omega_f * omega_f;
  Eigen::Matrix<double, 6, 6> damping = Eigen::Matrix<double, 6, 6>::Zero();  // as −D −ΩG on the RHS
  damping(4, 4) = damping(5, 5) = -2.0 * b.damping_ratio * omega_f;
  damping(2, 3) = r.polar_inertia_kgm2 * omega;   // J_t α̈_x = +J_pΩ α̇_y
  damping(3, 2) = -r.polar_inertia_kgm2 * omega;  // J_t α̈_y = −J_pΩ α̇_x
  Eigen::Matrix<double, 6, 1> inverse_mass;
  inverse_mass << 1.0 / r.mass_kg, 1.0 / r.mass_kg, 1.0 / r.transverse_inertia_kgm2,
      1.0 / r.transverse_inertia_kgm2, 1.0, 1.0;
  SystemMatrix a = SystemMatrix::Zero();
  a.block<6, 6>(0, 6).setIdentity();
  a.block<6, 6>(6, 0) = inverse_mass.asDiagonal() * stiffness;
  a.block<6, 6>(6, 6) = inverse_mass.asDiagonal() * damping;
  return a;
}

RotorMechanics::InputMatrix RotorMechanics::continuous_input() const {
  const auto& r = parameters_.rotor;
  InputMatrix bm = InputMatrix::Zero();
  bm(6, 0) = bm(7, 1) = 1.0 / r.mass_kg;
  bm(8, 2) = bm(9, 3) = 1.0 / r.transverse_inertia_kgm2;
  bm(10, 4) = bm(11, 5) = 1.0;
  return bm;
}

void RotorMechanics::discretise(double omega, double h, SystemMatrix& phi, InputMatrix& gamma) const {
  constexpr int n = kStates + kCoordinates;
  Eigen::Matrix<double, n, n> augmented = Eigen::Matrix<double, n, n>::Zero();
  augmented.block<kStates, kStates>(0, 0) = continuous_system(omega) * h;
  augmented.block<kStates, kCoordinates>(0, kStates) = continuous_input() * h;
  const Eigen::Matrix<double, n, n> e = matrix_exponential<n>(augmented);
  phi = e.block<kStates, kStates>(0, 0);
  gamma = e.block<kStates, kCoordinates>(0, kStates);
}

void RotorMechanics::prepare(double omega) {
  if (std::abs(omega - omega_cached_) <= parameters_.simulation.gyro_refresh_rad_per_s) return;
  omega_cached_ = omega;
  discretise(omega, step_s_, phi_, gamma_);
  contact_valid_ = false;
  ++refresh_count_;
}

RotorMechanics::State RotorMechanics::contact_free_response(const State& s, double omega) {
  if (!contact_valid_ || std::abs(omega - omega_contact_cached_) > parameters_.simulation.gyro_refresh_rad_per_s) {
    omega_contact_cached_ = omega;
    discretise(omega, contact_step_s_, phi_contact_, gamma_contact_);
    contact_valid_ = true;
    ++refresh_count_;
  }
  return phi_contact_.lazyProduct(s);
}

void RotorMechanics::advance_contact(State& s, const Coordinates& q, double omega) {
  s = add_contact_input(contact_free_response(s, omega), q);
}

}  // namespace rt::twin
