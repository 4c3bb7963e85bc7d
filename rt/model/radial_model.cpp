#include "rt/model/radial_model.hpp"

namespace rt::model {

ActuatorModel build_actuator(const MachineParameters& parameters) {
  const double bandwidth = parameters.current_loop_bandwidth_rad_s;
  ActuatorModel actuator;
  actuator.a = -bandwidth * Eigen::Matrix4d::Identity();
  actuator.b = bandwidth * Eigen::Matrix4d::Identity();
  actuator.c = Eigen::Matrix4d::Identity();
  return actuator;
}

RadialModel build_radial_model(const MachineParameters& parameters, double speed_rad_s) {
  RadialModel model;
  model.rotor = build_rigid_rotor(parameters, speed_rad_s);  // validates
  model.actuator = build_actuator(parameters);
  auto& ss = model.continuous;
  ss.a = Eigen::MatrixXd::Zero(kRadialStates, kRadialStates);
  ss.a.topLeftCorner(4, 4) = model.actuator.a;
  ss.a.bottomLeftCorner(8, 4) = model.rotor.b * model.actuator.c;
  ss.a.bottomRightCorner(8, 8) = model.rotor.a;
  ss.b = Eigen::MatrixXd::Zero(kRadialStates, 4);
  ss.b.topRows(4) = model.actuator.b;
  ss.c = Eigen::MatrixXd::Zero(4, kRadialStates);
  ss.c.rightCols(8) = model.rotor.c;
  return model;
}

}  // namespace rt::model
