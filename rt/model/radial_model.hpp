#pragma once
/// @file
/// Actuator (current loop) and the full radial model, paper eqs (8) and (10).
///
///   G_a(s) = ω_bw / (s + ω_bw) per axis:  A_a = −ω_bw I₄, B_a = ω_bw I₄, C_a = I₄     (8)
///   A = [A_a 0; B_r C_a A_r],  B = [B_a; 0],  C = [0 C_r]                            (10)
///
/// State order (the Octave reference order): x = [i (4, A); q_b (4, m); q̇_b (4, m/s)];
/// input: current references (A); output: sensor positions (m).

#include "rt/model/machine_parameters.hpp"
#include "rt/model/rigid_rotor.hpp"
#include "rt/model/state_space.hpp"

namespace rt::model {

inline constexpr int kRadialStates = 12;

struct ActuatorModel {
  Eigen::Matrix4d a;  ///< A_a = −ω_bw I
  Eigen::Matrix4d b;  ///< B_a = ω_bw I
  Eigen::Matrix4d c;  ///< C_a = I
};

struct RadialModel {
  RigidRotorModel rotor;
  ActuatorModel actuator;
  ContinuousStateSpace continuous;  ///< eq. (10), 12 states
};

ActuatorModel build_actuator(const MachineParameters& parameters);

/// Full model (10); throws std::invalid_argument naming the field on invalid parameters.
RadialModel build_radial_model(const MachineParameters& parameters, double speed_rad_s = 0.0);

}  // namespace rt::model
