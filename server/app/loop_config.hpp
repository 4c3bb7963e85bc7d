#pragma once
/// @file
/// The realtime loop's configuration derived from the machine parameters (clearances, limits, T_s).

#include "rt/loop/rig_loop.hpp"
#include "rt/model/machine_parameters.hpp"

namespace server::app {

rt::loop::LoopConfig loop_config_for(const rt::model::MachineParameters& machine);

}  // namespace server::app
