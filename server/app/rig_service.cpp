#include "server/app/rig_service.hpp"

#include <stdexcept>

#include "server/app/app_context.hpp"

namespace server::app {

std::unique_ptr<RigService> RigService::create(AppContext& ctx) {
  // The thread-owning realtime runtime of rt/loop is wired in here as it lands; until then the
  // server runs without a rig and every rig endpoint answers 503 (never a pretend rig).
  throw std::runtime_error("the realtime runtime for rig '" + ctx.config.rig + "' is not part of this build yet");
}

}  // namespace server::app
