#pragma once
/// @file
/// The loop configuration a machine implies: sample time, backup clearances for the supervisor, and
/// the drives' current limits. Header-only (it reads the plain MachineParameters struct).
#include "rt/loop/rig_loop.hpp"
#include "rt/model/machine_parameters.hpp"

namespace rt::loop {

inline LoopConfig loop_config_for(const rt::model::MachineParameters& machine) {
  LoopConfig cfg;
  cfg.sample_time_s = machine.sample_time_s;
  cfg.supervisor.clearance_m = machine.backup_clearance_m;
  cfg.supervisor.axial_clearance_m = machine.axial.clearance_m;
  cfg.radial_current_limit_a = machine.drive_current_limit_a;
  cfg.axial_current_limit_a = machine.axial.current_limit_a;
  return cfg;
}

}  // namespace rt::loop
