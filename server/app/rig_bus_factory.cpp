// Chooses the rig behind the loop from the --rig selector (validated by cfg::validate_rig_selector).
#include <stdexcept>

#include "server/app/app_context.hpp"
#include "server/app/rig_bus.hpp"

namespace server::app {

/// The master on `interface_name` with `config_dir`/ethercat.json, brought to OP (ethercat_rig_bus.cpp).
std::unique_ptr<RigBus> make_ethercat_rig_bus(const std::string& interface_name, const std::string& config_dir);

std::unique_ptr<RigBus> make_rig_bus(const AppContext& ctx) {
  const std::string& rig = ctx.config.rig;
  if (rig == "sim") return make_sim_rig_bus(ctx.config.config_dir);
  constexpr std::string_view ethercat_prefix = "ethercat:";
  if (rig.rfind(ethercat_prefix, 0) == 0) {
    // A real segment runs in real time: "virtual" would run cycles back to back, faster than the
    // frames travel, and count most of them as lost.
    if (ctx.config.rig_clock != "wall")
      throw std::runtime_error("rig '" + rig + "' runs on the wall clock: rig_clock = \"" + ctx.config.rig_clock +
                               "\" is only for --rig sim");
    return make_ethercat_rig_bus(rig.substr(ethercat_prefix.size()), ctx.config.config_dir);
  }
  throw std::runtime_error("rig '" + rig + "': must be \"sim\" or \"ethercat:<ifname>\"");
}

}  // namespace server::app
