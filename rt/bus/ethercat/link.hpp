#pragma once
/// @file
/// The link layer behind the master: send one frame, receive one frame with a deadline.

#include <array>
#include <cstdint>
#include <span>

namespace rt::bus::ethercat {

/// CLOCK_MONOTONIC in nanoseconds (vDSO; real-time safe).
std::int64_t monotonic_ns();

enum class SendResult : std::uint8_t { ok, link_down, error };

class Link {
 public:
  virtual ~Link() = default;
  /// Sends one complete Ethernet frame (without FCS). Real-time safe, never blocks for long.
  virtual SendResult send(std::span<const std::uint8_t> frame) = 0;
  /// Copies the next received EtherCAT frame into `buffer`. Returns its size, 0 when nothing arrived
  /// before `deadline_ns` (CLOCK_MONOTONIC), or -1 when the link is down.
  virtual int receive(std::span<std::uint8_t> buffer, std::int64_t deadline_ns) = 0;
  /// Whether the interface is up (may be a syscall: call it off the cycle or only after a failure).
  virtual bool is_up() = 0;
  /// Virtual-time links advance the emulated slaves; real links ignore it.
  virtual void advance_virtual_time(double /*dt_s*/) {}
  /// True for links whose time is `advance_virtual_time` (deadlines are not waited for).
  virtual bool virtual_time() const { return false; }
  /// Arrival time (CLOCK_MONOTONIC ns) of the frame last returned by `receive`, as stamped by the
  /// kernel when available; -1 when the link cannot tell (then the caller uses the time it read it).
  virtual std::int64_t last_receive_timestamp_ns() const { return -1; }
  /// Source MAC address used in frames.
  virtual std::array<std::uint8_t, 6> mac() const = 0;
};

}  // namespace rt::bus::ethercat
