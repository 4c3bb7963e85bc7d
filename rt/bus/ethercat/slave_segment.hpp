#pragma once
/// @file
/// A chain of emulated slaves as the frame sees it: each datagram passes slave 0, 1, ... in wire
/// order and returns to the master. After a frame that carried process data (LRD/LWR/LRW) the
/// slaves' application runs one cycle: the outputs of the drives that are in OP (safe outputs for
/// the others: controlword 0, zero current) go to the backend rig (any rt::bus::Bus, e.g. the twin's
/// SimBus or BenchRig), and the backend's inputs are written back into the slaves' input areas.
/// Used in-process (InProcessLink) and by the virtual-rig process behind a raw socket.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "rt/bus/bus.hpp"
#include "rt/bus/ethercat/config.hpp"
#include "rt/bus/ethercat/emulated_esc.hpp"
#include "rt/bus/ethercat/frame.hpp"

namespace rt::bus::ethercat {

class SlaveSegment {
 public:
  /// `backend` may be null (slaves without an application: inputs stay zero). Not owned.
  SlaveSegment(const EthercatConfig& config, Bus* backend);

  /// Processes one frame in place. Returns false (frame left untouched, as an ESC drops a frame
  /// with a bad FCS) when the frame does not parse.
  bool process(std::span<std::uint8_t> frame);
  /// Advances every slave's local time (SM watchdogs) and the backend's virtual time.
  void advance_time(double dt_s);
  /// One application cycle of `dt_s` with no frame on the wire (a link outage): the slaves' time
  /// advances, and the drives keep applying the last outputs the master wrote until their SM
  /// watchdog takes them to SAFE-OP (then the safe outputs), as a real segment's drives do.
  void run_without_frame(double dt_s);

  std::size_t size() const { return slaves_.size(); }
  EmulatedEsc& slave(std::size_t position) { return *slaves_[position]; }
  std::uint64_t frames_processed() const { return frames_processed_; }
  std::uint64_t frames_rejected() const { return frames_rejected_; }
  std::uint64_t application_cycles() const { return application_cycles_; }
  const ProcessOutputs& last_applied_outputs() const { return outputs_; }

 private:
  void run_application();

  std::vector<std::unique_ptr<EmulatedEsc>> slaves_;
  Bus* backend_;
  ParsedFrame parsed_{};
  ProcessOutputs outputs_{};
  ProcessInputs inputs_{};
  std::uint64_t frames_processed_ = 0;
  std::uint64_t frames_rejected_ = 0;
  std::uint64_t application_cycles_ = 0;
};

}  // namespace rt::bus::ethercat
