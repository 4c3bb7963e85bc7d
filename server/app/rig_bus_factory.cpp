// Chooses the rig behind the loop from the --rig selector.
#include <stdexcept>

#include "server/app/app_context.hpp"
#include "server/app/rig_bus.hpp"

namespace server::app {

std::unique_ptr<RigBus> make_rig_bus(const AppContext& ctx) {
  if (ctx.config.rig == "sim") return make_sim_rig_bus(ctx.config.config_dir);
  throw std::runtime_error("rig '" + ctx.config.rig + "': the EtherCAT bus is not wired into bc-server yet; use --rig sim");
}

}  // namespace server::app
