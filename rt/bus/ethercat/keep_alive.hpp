#pragma once
/// @file
/// Keeps a segment that was just brought to OP in OP until the realtime loop takes it over.
///
/// A slave in OP drops to SAFE-OP+ERR (AL status code 0x001B) when its output SyncManager is not
/// written for its watchdog time (100 ms by default on ESCs). Between the end of the bring-up and the
/// realtime loop's first cycle a server allocates, locks memory and starts threads, which can take
/// longer than that on a loaded machine, and the loop would start on a segment out of OP (its
/// supervisor would trip at once). So a background thread exchanges safe outputs (all zero: no
/// current, controlword "disable voltage") every cycle until the first `exchange` by the loop.
///
/// Handover without a lock: the loop's first `exchange` asks the thread to stop and waits until it
/// has (at most one keep-alive exchange and one cycle's sleep; the only sleep on the loop's path,
/// once, while the rotor is landed), then the loop owns
/// the bus; from then on `exchange` is a plain forward (one relaxed load). The pipelined frame in
/// flight is handed over with the bus, so the loop's first cycle already gets its reply.

#include <atomic>
#include <cstdint>
#include <thread>

#include "rt/bus/bus.hpp"
#include "rt/bus/ethercat/ethercat_bus.hpp"

namespace rt::bus::ethercat {

class KeepAliveBus final : public Bus {
 public:
  /// Starts exchanging safe outputs on `bus` (already started, in OP) every `cycle_us`.
  KeepAliveBus(EthercatBus& bus, std::uint32_t cycle_us);
  ~KeepAliveBus() override;
  KeepAliveBus(const KeepAliveBus&) = delete;
  KeepAliveBus& operator=(const KeepAliveBus&) = delete;

  /// The first call takes the bus over from the keep-alive thread; every call forwards to the bus.
  BusStatus exchange(const ProcessOutputs& outputs, ProcessInputs& inputs) override;
  void advance_virtual_time(double dt_s) override { bus_.advance_virtual_time(dt_s); }
  int latency_cycles() const override { return bus_.latency_cycles(); }
  PlantTime plant_time() const override { return bus_.plant_time(); }

  /// Exchanges the keep-alive thread made (for tests and the start-up report).
  std::uint64_t keep_alive_cycles() const { return keep_alive_cycles_.load(std::memory_order_relaxed); }

 private:
  enum Phase : int { keeping = 0, stop_requested = 1, stopped = 2 };
  void keep_alive(std::uint32_t cycle_us);
  void take_over();

  EthercatBus& bus_;
  std::atomic<int> phase_{keeping};
  std::atomic<std::uint64_t> keep_alive_cycles_{0};
  bool owned_by_loop_ = false;  // touched by the loop thread only
  std::thread thread_;
};

}  // namespace rt::bus::ethercat
