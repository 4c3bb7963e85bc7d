#pragma once
/// @file
/// The one interface the realtime loop uses to talk to the rig.

#include <cstdint>

#include "rt/bus/process_image.hpp"

namespace rt::bus {

/// Result of one bus exchange. Nothing on the cyclic path throws.
enum class BusStatus : std::uint8_t {
  ok = 0,
  frame_lost,          ///< no reply before the deadline (inputs keep their last values)
  working_counter_low, ///< reply arrived but not every slave processed it
  slave_not_op,        ///< a slave left OP
  link_down,           ///< the interface is down
};

const char* to_string(BusStatus status);

/// Which clock the rig's physics runs on. It decides what a late loop cycle costs, and so whether
/// overruns may trip the rig (rt/loop/rig_loop.hpp, OverrunPolicy) and how the wall-clock loop is
/// paced (rt/loop/rig_runtime.hpp, WallPacing).
enum class PlantTime : std::uint8_t {
  /// The plant moves on its own time (hardware; ecat-virtual-rig driven on the wall clock): while the
  /// loop misses deadlines the rotor is out of control.
  continuous = 0,
  /// The plant advances exactly one cycle per exchange (the twin over SimBus stepping on exchange,
  /// the design model, ecat-virtual-rig in lockstep): a late cycle delays the plant with the loop and
  /// changes nothing physical.
  per_exchange = 1,
};

const char* to_string(PlantTime time);

/// A fieldbus as seen by the realtime loop. Both calls are real-time safe: no allocation, no lock,
/// no blocking beyond the bus's own bounded deadline.
///
/// Per cycle the loop calls `exchange(outputs, inputs)` exactly once. An implementation may be
/// pipelined (the inputs belong to the previous cycle's frame); it states its latency in cycles.
class Bus {
 public:
  virtual ~Bus() = default;
  /// Sends `outputs` and fills `inputs` with the newest inputs. Returns the status of this exchange.
  virtual BusStatus exchange(const ProcessOutputs& outputs, ProcessInputs& inputs) = 0;
  /// Advances the rig by one cycle when the rig is simulated in virtual time; no-op on real hardware.
  virtual void advance_virtual_time(double /*dt_s*/) {}
  /// Number of cycles between writing outputs and seeing their effect in the inputs.
  virtual int latency_cycles() const = 0;
  /// Which clock the plant runs on. Hardware is `continuous`, which is why that is the default.
  virtual PlantTime plant_time() const { return PlantTime::continuous; }
};

}  // namespace rt::bus
