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
};

}  // namespace rt::bus
