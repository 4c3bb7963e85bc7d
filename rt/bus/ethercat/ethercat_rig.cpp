#include "rt/bus/ethercat/ethercat_rig.hpp"

#include <stdexcept>

namespace rt::bus::ethercat {

std::unique_ptr<EthercatRig> EthercatRig::open(const std::string& interface_name, const EthercatConfig& config,
                                               bool busy_poll, CycleTiming timing) {
  if (const std::string problem = validate(config); !problem.empty()) {
    throw std::runtime_error("ethercat config: " + problem);
  }
  std::unique_ptr<EthercatRig> rig(new EthercatRig());
  rig->config_ = config;
  rig->timing_ = timing;
  rig->link_ = std::make_unique<RawSocketLink>(interface_name, busy_poll);
  rig->bus_ = std::make_unique<EthercatBus>(*rig->link_, config, timing);
  rig->bring_up_ = rig->bus_->start();
  if (!rig->bring_up_.ok) {
    throw std::runtime_error("ethercat bring-up on \"" + interface_name + "\" failed: " + rig->bring_up_.error);
  }
  rig->keep_alive_ = std::make_unique<KeepAliveBus>(*rig->bus_, config.cycle_us);
  return rig;
}

}  // namespace rt::bus::ethercat
