#pragma once
// Gain sets from the project's own step II-III designs (rt/design) for the Table 1 machine.
#include "rt/control/gain_set.hpp"
#include "rt/design/axial_pid.hpp"
#include "rt/design/gain_set_conversion.hpp"
#include "rt/design/radial_design.hpp"
#include "rt/model/machine_parameters.hpp"

namespace rt_test {

/// `observer_factor` ≤ 0 keeps the design default observer (the steady-state Kalman predictor);
/// > 0 selects the paper's pole-placement observer that much faster than the closed loop.
inline rt::control::RadialGainSet radial_gains(const rt::model::MachineParameters& m, rt::design::DesignMethod method,
                                               double observer_factor = 0.0, double max_output_deviation_m = 0.0) {
  rt::design::RadialDesignRequest request = rt::design::default_request(m, method);
  if (observer_factor > 0.0) {
    request.observer_method = rt::design::ObserverMethod::pole_placement;
    request.observer_factor = observer_factor;
  }
  if (max_output_deviation_m > 0.0) request.max_output_deviation_m = max_output_deviation_m;
  return rt::design::to_radial_gain_set(rt::design::design_radial(m, request));
}

inline rt::control::AxialPidGains axial_gains(const rt::model::MachineParameters& m) {
  return rt::design::to_axial_pid_gains(rt::design::design_axial_pid(m.axial), m.sample_time_s);
}

}  // namespace rt_test
