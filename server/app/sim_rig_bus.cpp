// The digital twin behind the simulated bus (--rig sim).
#include <filesystem>
#include <iostream>

#include "config/loader/rig_sim_config.hpp"
#include "rt/bus/sim/sim_bus.hpp"
#include "server/app/rig_bus.hpp"

namespace server::app {

namespace {

class SimRigBus final : public RigBus {
 public:
  SimRigBus(const rt::twin::RigSimParameters& twin, std::string source)
      // One twin cycle per loop cycle: the twin's time is the loop's cycle count, paced by the wall
      // clock. A late cycle delays the twin as well instead of letting the plant run on under a
      // controller whose estimator assumes one T_s per cycle, so VM wake-up jitter (counted and
      // reported as overruns) cannot corrupt the simulated physics.
      : bus_(twin, rt::bus::sim::StepMode::on_exchange), source_(std::move(source)) {}

  rt::bus::Bus& bus() override { return bus_; }
  nlohmann::json describe() const override { return {{"rig_parameters", source_}}; }

 private:
  rt::bus::sim::SimBus bus_;
  std::string source_;
};

}  // namespace

std::unique_ptr<RigBus> make_sim_rig_bus(const std::string& config_dir) {
  // The twin's "true" rig from config/rig-sim.json (errors name the key); the nominal Table 1
  // values only when the file is absent, and the state says which.
  const auto file = std::filesystem::path(config_dir) / "rig-sim.json";
  if (std::filesystem::exists(file))
    return std::make_unique<SimRigBus>(cfg::load_rig_sim_config(file.string()), file.string());
  std::cerr << "bc-server: " << file.string() << " not found; the twin runs with its nominal parameters\n";
  return std::make_unique<SimRigBus>(rt::twin::RigSimParameters{},
                                     "twin nominal parameters (paper Table 1): " + file.string() + " not found");
}

}  // namespace server::app
