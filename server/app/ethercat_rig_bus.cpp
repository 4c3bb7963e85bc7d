// The machine's slaves on an EtherCAT segment (--rig ethercat:<ifname>): the raw-socket master of
// rt/bus/ethercat, brought to OP before the loop starts, and its link, slaves and fault counters
// for GET /api/rig/state.
//
// Faults reach the server twice: the bus counts every one (FaultCounters, reported here) and returns
// a non-ok BusStatus for the cycle, so the loop's supervisor trips with cause "bus_fault" after its
// consecutive bus errors (or "drive_fault" for a drive's fault word); the bus itself sends safe
// outputs after `consecutive_failures_to_trip` failed cycles. Slaves that left OP are walked back
// to OP by the bus inside the cyclic frame, so recovery needs no restart: once the counters stop
// rising, POST /api/rig/reset takes the tripped rig back to landed.
#include <filesystem>
#include <stdexcept>

#include "config/loader/ethercat_config.hpp"
#include "rt/bus/ethercat/ethercat_rig.hpp"
#include "rt/bus/ethercat/registers.hpp"
#include "server/app/rig_bus.hpp"

namespace server::app {

namespace {

using rt::bus::ethercat::AlState;
using rt::bus::ethercat::EthercatRig;
using rt::bus::ethercat::FaultSnapshot;

const char* al_state_name(std::uint16_t status) {
  if (status == 0) return nullptr;  // not read since bring-up (the bus reads it only while recovering)
  return rt::bus::ethercat::to_string(static_cast<AlState>(status & 0x0F));
}

class EthercatRigBus final : public RigBus {
 public:
  explicit EthercatRigBus(std::unique_ptr<EthercatRig> rig) : rig_(std::move(rig)) {}

  rt::bus::Bus& bus() override { return rig_->cyclic_bus(); }

  nlohmann::json describe() const override {
    const FaultSnapshot f = rig_->bus().snapshot();
    const auto& config = rig_->config();
    const auto& up = rig_->bring_up();
    nlohmann::json slaves = nlohmann::json::array();
    for (std::size_t p = 0; p < config.slaves.size(); ++p) {
      const char* state = al_state_name(f.al_status[p]);
      slaves.push_back({{"position", p},
                        {"name", config.slaves[p].name},
                        {"role", rt::bus::ethercat::to_string(config.slaves[p].role)},
                        {"last_al_state", state ? nlohmann::json(state) : nlohmann::json(nullptr)},
                        {"al_error", (f.al_status[p] & rt::bus::ethercat::kAlErrorFlag) != 0},
                        {"last_al_status_code", f.al_status_code[p]}});
    }
    const std::uint16_t segment = f.segment_al_state & 0x0F;
    return {{"rig_parameters", "the machine's slaves on EtherCAT interface " + rig_->interface_name() +
                                   " (what sits behind them is not known to the master)"},
            {"ethercat",
             {{"interface", rig_->interface_name()},
              {"link_up", rig_->link_up()},
              {"cycle_us", config.cycle_us},
              {"cycle_timing", rig_->timing() == rt::bus::ethercat::CycleTiming::lockstep ? "lockstep" : "real_time"},
              {"slaves_found", up.slaves_found},
              {"seconds_to_op", up.seconds_to_op},
              {"bring_up_frames", up.frames},
              {"segment_al_state", segment ? nlohmann::json(rt::bus::ethercat::to_string(static_cast<AlState>(segment)))
                                           : nlohmann::json(nullptr)},
              {"all_op", segment == static_cast<std::uint16_t>(AlState::op) && f.consecutive_failures == 0},
              {"last_round_trip_us", static_cast<double>(f.last_round_trip_ns) * 1e-3},
              {"last_lrw_wkc", f.last_lrw_wkc},
              {"expected_lrw_wkc", rig_->bus().expected_lrw_wkc()},
              {"consecutive_failures_to_trip", config.consecutive_failures_to_trip},
              {"slaves", slaves},
              {"faults",
               {{"cycles", f.cycles},
                {"frames_lost", f.frames_lost},
                {"working_counter_low", f.working_counter_low},
                {"slave_not_op", f.slave_not_op},
                {"link_down", f.link_down},
                {"drive_faults", f.drive_faults},
                {"stale_frames", f.stale_frames},
                {"consecutive_failures", f.consecutive_failures},
                {"bus_trips", f.trips},
                {"recoveries_to_op", f.recoveries},
                {"safe_outputs", f.tripped}}}}}};
  }

 private:
  std::unique_ptr<EthercatRig> rig_;
};

}  // namespace

std::unique_ptr<RigBus> make_ethercat_rig_bus(const std::string& interface_name, const std::string& config_dir,
                                              bool lockstep) {
  const auto file = std::filesystem::path(config_dir) / "ethercat.json";
  if (!std::filesystem::exists(file))
    throw std::runtime_error("--rig ethercat:" + interface_name + " needs " + file.string() + " (slaves and cycle)");
  // Both throw with the reason: cfg::EthercatConfigError names the key and value; open() names the
  // interface, or the slave and its AL status code.
  const auto config = cfg::load_ethercat_config(file);
  using rt::bus::ethercat::CycleTiming;
  return std::make_unique<EthercatRigBus>(
      EthercatRig::open(interface_name, config, false, lockstep ? CycleTiming::lockstep : CycleTiming::real_time));
}

}  // namespace server::app
