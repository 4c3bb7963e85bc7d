#include "rt/model/rigid_rotor.hpp"

#include <Eigen/LU>
#include <cmath>
#include <stdexcept>

namespace rt::model {
namespace {

Eigen::Matrix4d lever_transform(double drive_end_m, double non_drive_end_m) {
  // Rows: x_D, y_D, x_ND, y_ND; columns: x, y, α_x, α_y. x(z) = x + z α_y, y(z) = y + z α_x,
  // with the drive end at z = −drive_end_m and the non-drive end at z = +non_drive_end_m.
  Eigen::Matrix4d t;
  t << 1, 0, 0, -drive_end_m,
       0, 1, -drive_end_m, 0,
       1, 0, 0, non_drive_end_m,
       0, 1, non_drive_end_m, 0;
  return t;
}

}  // namespace

RigidRotorModel build_rigid_rotor(const MachineParameters& parameters, double speed_rad_s) {
  const auto issues = validate_machine_parameters(parameters);
  if (!issues.empty()) throw std::invalid_argument("machine parameters: " + describe_issues(issues));
  if (!std::isfinite(speed_rad_s)) throw std::invalid_argument("speed_rad_s: must be finite");

  RigidRotorModel model;
  model.speed_rad_s = speed_rad_s;
  model.mass_matrix = Eigen::Vector4d(parameters.mass_kg, parameters.mass_kg, parameters.transverse_inertia_kgm2,
                                      parameters.transverse_inertia_kgm2)
                          .asDiagonal();
  model.gyroscopic_matrix.setZero();
  model.gyroscopic_matrix(2, 3) = parameters.polar_inertia_kgm2;
  model.gyroscopic_matrix(3, 2) = -parameters.polar_inertia_kgm2;
  model.bearing_transform = lever_transform(parameters.a_m, parameters.b_m);
  model.sensor_transform = lever_transform(parameters.c_m, parameters.d_m);
  model.position_stiffness = parameters.position_stiffness_n_per_m * Eigen::Matrix4d::Identity();
  model.current_stiffness = parameters.current_stiffness_n_per_a * Eigen::Matrix4d::Identity();

  const Eigen::Matrix4d tb_inv = model.bearing_transform.inverse();
  model.bearing_mass_matrix = tb_inv.transpose() * model.mass_matrix * tb_inv;
  const Eigen::Matrix4d gyro_bearing = tb_inv.transpose() * model.gyroscopic_matrix * tb_inv;
  const Eigen::Matrix4d mb_inv = model.bearing_mass_matrix.inverse();

  model.a.setZero();
  model.a.topRightCorner<4, 4>().setIdentity();
  model.a.bottomLeftCorner<4, 4>() = mb_inv * model.position_stiffness;
  model.a.bottomRightCorner<4, 4>() = -speed_rad_s * mb_inv * gyro_bearing;
  model.b.setZero();
  model.b.bottomRows<4>() = mb_inv * model.current_stiffness;
  model.c.setZero();
  model.c.leftCols<4>() = model.sensor_transform * tb_inv;
  return model;
}

}  // namespace rt::model
