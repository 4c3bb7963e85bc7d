#pragma once
// Gain sets from the project's own step II-III designs (rt/design) for the Table 1 machine.
#include "rt/control/gain_set.hpp"
#include "rt/design/axial_pid.hpp"
#include "rt/design/gain_set_conversion.hpp"
#include "rt/design/radial_design.hpp"
#include "rt/model/machine_parameters.hpp"

namespace rt_test {

inline rt::control::RadialGainSet radial_gains(const rt::model::MachineParameters& m, rt::design::DesignMethod method) {
  return rt::design::to_radial_gain_set(rt::design::design_radial(m, rt::design::default_request(m, method)));
}

inline rt::control::AxialPidGains axial_gains(const rt::model::MachineParameters& m) {
  return rt::design::to_axial_pid_gains(rt::design::design_axial_pid(m.axial), m.sample_time_s);
}

}  // namespace rt_test
