#pragma once
/// @file
/// Raw Ethernet link on a named interface: AF_PACKET / SOCK_RAW bound to EtherType 0x88A4,
/// promiscuous, qdisc bypass. Frames the socket itself transmitted (PACKET_OUTGOING) are ignored.
/// `receive` polls with MSG_DONTWAIT until the deadline: busy (lowest latency, burns the core) or
/// with ppoll between attempts (`busy_poll = false`). Receive times come from SO_TIMESTAMPNS.

#include <array>
#include <cstdint>
#include <string>

#include "rt/bus/ethercat/link.hpp"

namespace rt::bus::ethercat {

class RawSocketLink final : public Link {
 public:
  /// Opens the socket; throws std::runtime_error naming the interface and errno text on failure
  /// (not real-time: call before the loop starts).
  explicit RawSocketLink(const std::string& interface_name, bool busy_poll = true);
  ~RawSocketLink() override;
  RawSocketLink(const RawSocketLink&) = delete;
  RawSocketLink& operator=(const RawSocketLink&) = delete;

  SendResult send(std::span<const std::uint8_t> frame) override;
  int receive(std::span<std::uint8_t> buffer, std::int64_t deadline_ns) override;
  bool is_up() override;
  std::array<std::uint8_t, 6> mac() const override { return mac_; }
  std::int64_t last_receive_timestamp_ns() const override { return last_rx_ns_; }
  const std::string& interface_name() const { return interface_name_; }

 private:
  std::string interface_name_;
  bool busy_poll_;
  int fd_ = -1;
  int ifindex_ = 0;
  std::array<std::uint8_t, 6> mac_{};
  std::int64_t last_rx_ns_ = -1;
  std::int64_t realtime_minus_monotonic_ns_ = 0;  // kernel stamps are CLOCK_REALTIME
};

}  // namespace rt::bus::ethercat
