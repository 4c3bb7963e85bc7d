#pragma once
/// @file
/// Designs → the runtime gain sets of rt/control/gain_set.hpp (bounded-capacity, non-allocating).

#include "rt/control/gain_set.hpp"
#include "rt/design/axial_pid.hpp"
#include "rt/design/radial_design.hpp"

namespace rt::design {

/// Copies Φ, Γ, C, K, K_I, L and the integrator convention. Throws DesignError (dimension_mismatch)
/// if the design has more than kMaxEstimatorStates states or not 4 inputs/outputs.
rt::control::RadialGainSet to_radial_gain_set(const RadialDesign& design);

rt::control::AxialPidGains to_axial_pid_gains(const AxialPidDesign& design, double sample_time_s);

}  // namespace rt::design
