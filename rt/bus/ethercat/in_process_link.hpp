#pragma once
/// @file
/// A link whose wire is an in-process SlaveSegment: `send` passes the frame through the emulated
/// slaves at once and queues the reply; `receive` returns queued replies immediately (virtual
/// time: deadlines are not waited for). Fault injection for tests: drop frames, take the link down.

#include <array>
#include <cstdint>

#include "rt/bus/ethercat/frame.hpp"
#include "rt/bus/ethercat/link.hpp"
#include "rt/bus/ethercat/slave_segment.hpp"

namespace rt::bus::ethercat {

class InProcessLink final : public Link {
 public:
  explicit InProcessLink(SlaveSegment& segment) : segment_(segment) {}

  SendResult send(std::span<const std::uint8_t> frame) override;
  int receive(std::span<std::uint8_t> buffer, std::int64_t deadline_ns) override;
  bool is_up() override { return up_; }
  void advance_virtual_time(double dt_s) override { segment_.advance_time(dt_s); }
  bool virtual_time() const override { return true; }
  std::array<std::uint8_t, 6> mac() const override { return {0x02, 0, 0, 0, 0, 0x01}; }

  /// The next `count` frames are lost on the wire (never reach the slaves).
  void drop_next(std::uint32_t count) { drop_remaining_ = count; }
  /// Replies of the next `count` frames are lost on the way back (the slaves did process them).
  void drop_next_replies(std::uint32_t count) { drop_replies_remaining_ = count; }
  void set_up(bool up) { up_ = up; }
  /// The next reply is held back (as a switch buffering it) until `release_held_reply`, which
  /// delivers it ahead of everything queued: a reply that arrives very late.
  void hold_next_reply() { hold_next_ = true; }
  void release_held_reply();
  std::uint64_t frames_sent() const { return frames_sent_; }

 private:
  static constexpr std::size_t kQueueDepth = 8;
  SlaveSegment& segment_;
  std::array<std::array<std::uint8_t, kMaxFrameBytes>, kQueueDepth> queue_{};
  std::array<std::size_t, kQueueDepth> sizes_{};
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  bool up_ = true;
  std::uint32_t drop_remaining_ = 0;
  std::uint32_t drop_replies_remaining_ = 0;
  std::uint64_t frames_sent_ = 0;
  bool hold_next_ = false;
  std::array<std::uint8_t, kMaxFrameBytes> held_{};
  std::size_t held_size_ = 0;
};

}  // namespace rt::bus::ethercat
