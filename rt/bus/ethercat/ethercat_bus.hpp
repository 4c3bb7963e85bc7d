#pragma once
/// @file
/// The EtherCAT master as the realtime loop sees it: an rt::bus::Bus.
///
/// Per `exchange` (pipelined, as IgH / SOEM's ec_sample): receive the reply of the frame sent in the
/// previous cycle (waiting at most `receive_timeout_us`), check it, then send this cycle's frame.
/// The cyclic frame holds
///   1. LRW over the logical image (ProcessOutputs bytes then ProcessInputs bytes), expected WKC
///      = 3 per drive (read + write) + 1 for the sensor terminal = 16 for the fixed layout;
///   2. BRD of AL status 0x0130: WKC = slave count, the ORed state must be exactly OP;
///   3. NOP whose 32-bit address field carries the frame's sequence number (slaves ignore NOP), so
///      a reply is matched by index and sequence even after the 7-bit index has wrapped.
/// While a slave is out of OP, recovery datagrams ride in the same frame (one step per cycle and
/// slave: acknowledge error -> PRE-OP -> SM/FMMU + SAFE-OP -> OP), followed by an FPRD of each
/// slave's AL status, so a slave returns to OP without restarting anything.
///
/// Latency: outputs sent in cycle k are applied by the drives when frame k passes; the inputs
/// sampled after that ride in frame k+1, whose reply is read in cycle k+2: `latency_cycles() == 2`.
///
/// Faults (each counted in `FaultCounters`, readable from any thread): lost frame, short working
/// counter, slave out of OP, link down, drive fault statusword. After
/// `consecutive_failures_to_trip` failed cycles in a row (lost, short, not OP or link down; a drive
/// in FAULT is counted but is not a failed cycle: the frames pass, and the loop's per-drive policy
/// decides what the fault means) the bus latches `tripped`: it sends safe outputs regardless of what the loop writes — zero current, and
/// the loop's controlword only if it is not "enable operation" (so shutdown and fault reset still
/// reach the drives), otherwise "disable voltage". The latch releases when the bus is healthy again and either the loop
/// has itself commanded every drive out of "enable operation", or `clear_trip()` was called.
///
/// Real-time: `exchange` performs no allocation, lock or logging (fixed buffers, relaxed atomics).

#include <array>
#include <atomic>
#include <cstdint>

#include "rt/bus/bus.hpp"
#include "rt/bus/ethercat/config.hpp"
#include "rt/bus/ethercat/frame.hpp"
#include "rt/bus/ethercat/link.hpp"
#include "rt/bus/ethercat/master.hpp"
#include "rt/bus/ethercat/registers.hpp"

namespace rt::bus::ethercat {

inline constexpr std::size_t kMaxSlaves = kDriveCount + 1;

/// How the cyclic exchange waits for the previous cycle's reply.
enum class CycleTiming : std::uint8_t {
  /// At most `receive_timeout_us` (< one cycle): the loop runs on the wall clock, a late reply is a
  /// lost frame. The mode for hardware; the plant's time is `continuous`.
  real_time,
  /// Up to `frame_timeout_us` (10 ms by default): for a loop on virtual time (cycles back to back)
  /// against `ecat-virtual-rig --lockstep`, whose plant steps once per frame (`per_exchange`). Every
  /// cycle is one round trip over the real link, whatever the machine's load; only a reply later
  /// than the frame timeout counts as lost. An exchange that has nothing to wait for (the link is
  /// down) sleeps out the rest of one cycle, so an outage passes at the cycle rate instead of
  /// spinning the loop's clock ahead. Meaningless on hardware, whose physics does not wait.
  lockstep,
};

/// Fault and traffic counters (monotonic; relaxed atomics so the server can read them any time).
struct FaultCounters {
  std::atomic<std::uint64_t> cycles{0};
  std::atomic<std::uint64_t> frames_lost{0};
  std::atomic<std::uint64_t> working_counter_low{0};
  std::atomic<std::uint64_t> slave_not_op{0};
  std::atomic<std::uint64_t> link_down{0};
  std::atomic<std::uint64_t> drive_faults{0};     ///< rising edges of a drive's fault statusword
  std::atomic<std::uint64_t> trips{0};
  std::atomic<std::uint64_t> recoveries{0};       ///< times every slave returned to OP after leaving it
  std::atomic<std::uint64_t> stale_frames{0};     ///< replies of older frames discarded
  std::atomic<std::uint32_t> consecutive_failures{0};
  std::atomic<bool> tripped{false};
  std::atomic<std::uint16_t> last_lrw_wkc{0};
  std::atomic<std::uint16_t> segment_al_state{0};  ///< ORed AL state of the last reply's BRD (0x08 = all OP)
  std::atomic<std::int64_t> last_round_trip_ns{0}; ///< send → arrival of the last matched reply
  std::array<std::atomic<std::uint16_t>, kMaxSlaves> al_status{};       ///< last seen per slave (recovery)
  std::array<std::atomic<std::uint16_t>, kMaxSlaves> al_status_code{};  ///< last non-zero code per slave
};

/// Plain copy of the counters for reporting.
struct FaultSnapshot {
  std::uint64_t cycles, frames_lost, working_counter_low, slave_not_op, link_down, drive_faults, trips, recoveries,
      stale_frames;
  std::uint32_t consecutive_failures;
  bool tripped;
  std::uint16_t last_lrw_wkc;
  std::uint16_t segment_al_state;
  std::int64_t last_round_trip_ns;
  std::array<std::uint16_t, kMaxSlaves> al_status, al_status_code;
};

class EthercatBus final : public Bus {
 public:
  /// `config` must pass validate(). Does not talk to the bus until `start()`.
  EthercatBus(Link& link, const EthercatConfig& config, CycleTiming timing = CycleTiming::real_time);

  /// Bring-up to OP (blocking, not real-time). The bus is usable for `exchange` only after success.
  BringUpResult start();

  BusStatus exchange(const ProcessOutputs& outputs, ProcessInputs& inputs) override;
  void advance_virtual_time(double dt_s) override { link_.advance_virtual_time(dt_s); }
  int latency_cycles() const override { return 2; }
  PlantTime plant_time() const override {
    return timing_ == CycleTiming::lockstep ? PlantTime::per_exchange : PlantTime::continuous;
  }
  CycleTiming timing() const { return timing_; }

  /// Requests release of a latched trip (any thread); honoured at the next healthy cycle.
  void clear_trip() { clear_trip_requested_.store(true, std::memory_order_relaxed); }
  bool tripped() const { return counters_.tripped.load(std::memory_order_relaxed); }
  const FaultCounters& counters() const { return counters_; }
  FaultSnapshot snapshot() const;
  std::uint16_t expected_lrw_wkc() const { return expected_lrw_wkc_; }
  /// Round-trip time of the last matched reply, ns: from sending frame k to its arrival (kernel
  /// receive timestamp where the link has one, else the time `exchange` read it).
  std::int64_t last_round_trip_ns() const { return counters_.last_round_trip_ns.load(std::memory_order_relaxed); }

 private:
  enum class ReplyStatus : std::uint8_t { ok, lost, link_down };
  ReplyStatus receive_reply();
  BusStatus evaluate_reply(ProcessInputs& inputs);
  bool send_frame(const ProcessOutputs& outputs);
  void add_recovery_datagrams();

  Link& link_;
  EthercatConfig config_;
  CycleTiming timing_;
  std::int64_t receive_timeout_ns_;
  bool pacing_ = false;              // lockstep: pacing a link outage
  std::int64_t pace_deadline_ns_ = 0;
  Master master_;
  std::size_t slave_count_;
  std::uint16_t expected_lrw_wkc_ = 0;
  std::array<SlaveMapping, kMaxSlaves> mappings_{};

  FrameBuilder builder_;
  std::array<std::uint8_t, kMaxFrameBytes> rx_{};
  ParsedFrame reply_{};
  std::uint8_t cyclic_index_ = 0;  // 0x00..0x7F: cyclic frames; the master's acyclic ones use 0x80..
  bool in_flight_ = false;
  bool last_send_link_down_ = false;
  std::uint8_t in_flight_index_ = 0;
  std::uint32_t in_flight_sequence_ = 0;
  std::int64_t in_flight_sent_ns_ = 0;
  bool recovering_ = false;
  bool recovery_states_known_ = false;
  std::size_t recovery_action_datagrams_ = 0;  // recovery writes in the frame in flight
  std::size_t status_datagrams_ = 0;  // per-slave FPRDs in the frame in flight (after the writes)
  std::array<std::uint16_t, kMaxSlaves> slave_status_{};
  std::array<bool, kDriveCount> drive_fault_{};
  ProcessOutputs safe_outputs_{};
  std::atomic<bool> clear_trip_requested_{false};
  FaultCounters counters_;
  bool started_ = false;
};

}  // namespace rt::bus::ethercat
