#pragma once
/// @file
/// The rig behind the realtime loop, as the server chooses it: the digital twin on the simulated
/// bus (`--rig sim`, the default) or an EtherCAT segment on an interface (`--rig ethercat:<ifname>`).
/// RigService runs the same loop over either; only this object knows which one it is.

#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "rt/bus/bus.hpp"

namespace server::app {

struct AppContext;

class RigBus {
 public:
  virtual ~RigBus() = default;
  /// The bus the loop exchanges process data with; lives as long as this object.
  virtual rt::bus::Bus& bus() = 0;
  /// What the rig is, for GET /api/rig/state ("rig_parameters", bus counters, link state).
  virtual nlohmann::json describe() const = 0;
};

/// The twin on the simulated bus, with `config_dir`/rig-sim.json as its truth (nominal Table 1
/// values, said so in describe(), when that file is absent).
std::unique_ptr<RigBus> make_sim_rig_bus(const std::string& config_dir);

/// Picks the rig from ctx.config.rig. Throws std::runtime_error naming what is wrong (unknown
/// selector, missing interface, a slave that does not reach OP).
std::unique_ptr<RigBus> make_rig_bus(const AppContext& ctx);

}  // namespace server::app
