#pragma once
/// @file
/// Axial point-mass model, paper eq. (11): m z̈ = K_x z + K_i i.
///   state [z (m); ż (m/s)], input i (A), output z (m)
///   A = [0 1; K_x/m 0], B = [0; K_i/m], C = [1 0]; open-loop poles ±√(K_x/m).

#include "rt/model/machine_parameters.hpp"
#include "rt/model/state_space.hpp"

namespace rt::model {

ContinuousStateSpace build_axial_model(const AxialBearingParameters& axial);

}  // namespace rt::model
