// Chooses the rig behind the loop from the --rig selector (validated by cfg::validate_rig_selector).
#include <stdexcept>

#include "server/app/app_context.hpp"
#include "server/app/rig_bus.hpp"

namespace server::app {

/// The master on `interface_name` with `config_dir`/ethercat.json, brought to OP (ethercat_rig_bus.cpp);
/// `lockstep` for a loop on virtual time against a virtual rig (rt::bus::ethercat::CycleTiming).
std::unique_ptr<RigBus> make_ethercat_rig_bus(const std::string& interface_name, const std::string& config_dir,
                                              bool lockstep);

std::unique_ptr<RigBus> make_rig_bus(const AppContext& ctx) {
  const std::string& rig = ctx.config.rig;
  if (rig == "sim") return make_sim_rig_bus(ctx.config.config_dir);
  constexpr std::string_view ethercat_prefix = "ethercat:";
  if (rig.rfind(ethercat_prefix, 0) == 0) {
    // "wall": the hardware mode, a reply later than receive_timeout_us is a lost frame. "virtual":
    // cycles back to back, each waiting for its round trip, so a virtual rig whose twin steps once
    // per frame runs the same physics on a loaded machine (tests; meaningless on hardware).
    return make_ethercat_rig_bus(rig.substr(ethercat_prefix.size()), ctx.config.config_dir,
                                 ctx.config.rig_clock == "virtual");
  }
  throw std::runtime_error("rig '" + rig + "': must be \"sim\" or \"ethercat:<ifname>\"");
}

}  // namespace server::app
