#pragma once
/// @file
/// What the server needs for `--rig ethercat:<ifname>`: the raw-socket link on the interface and the
/// EtherCAT bus over it, brought up to OP. Not real-time (opens a socket, allocates, blocks for the
/// bring-up); the `bus()` it hands out is what goes to the realtime loop (rt::loop::RigRuntime).
///
///   auto config = cfg::load_ethercat_config("config/ethercat.json");
///   auto rig = rt::bus::ethercat::EthercatRig::open("eth1", config);   // throws with the reason
///   rt::loop::RigRuntime runtime(loop_config, rig->cyclic_bus());
///   ... rig->bus().snapshot() for the fault counters (any thread) ...

#include <memory>
#include <string>

#include "rt/bus/ethercat/config.hpp"
#include "rt/bus/ethercat/ethercat_bus.hpp"
#include "rt/bus/ethercat/keep_alive.hpp"
#include "rt/bus/ethercat/raw_socket_link.hpp"

namespace rt::bus::ethercat {

class EthercatRig {
 public:
  /// Validates `config`, opens `interface_name`, brings the segment to OP. Throws
  /// std::runtime_error naming the config field, the interface or the failing slave and AL status code.
  static std::unique_ptr<EthercatRig> open(const std::string& interface_name, const EthercatConfig& config,
                                           bool busy_poll = false, CycleTiming timing = CycleTiming::real_time);

  /// The master itself: counters (`snapshot()`), `clear_trip()`. Not for the loop: see cyclic_bus().
  EthercatBus& bus() { return *bus_; }
  const EthercatBus& bus() const { return *bus_; }
  /// What the realtime loop exchanges with: the master, kept in OP by a keep-alive thread from the
  /// end of the bring-up until this bus's first `exchange` (keep_alive.hpp).
  Bus& cyclic_bus() { return *keep_alive_; }
  const BringUpResult& bring_up() const { return bring_up_; }
  const std::string& interface_name() const { return link_->interface_name(); }
  const EthercatConfig& config() const { return config_; }
  CycleTiming timing() const { return timing_; }
  /// Whether the interface is up and running (one ioctl; any thread, never from the cycle).
  bool link_up() const { return link_->is_up(); }

 private:
  EthercatRig() = default;
  std::unique_ptr<RawSocketLink> link_;
  std::unique_ptr<EthercatBus> bus_;
  std::unique_ptr<KeepAliveBus> keep_alive_;  // declared after bus_: stopped before the bus goes
  BringUpResult bring_up_;
  EthercatConfig config_;
  CycleTiming timing_ = CycleTiming::real_time;
};

}  // namespace rt::bus::ethercat
