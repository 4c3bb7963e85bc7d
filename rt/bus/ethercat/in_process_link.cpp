#include "rt/bus/ethercat/in_process_link.hpp"

#include <cstring>
#include <ctime>

namespace rt::bus::ethercat {

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

SendResult InProcessLink::send(std::span<const std::uint8_t> frame) {
  if (!up_) return SendResult::link_down;
  if (frame.size() > kMaxFrameBytes) return SendResult::error;
  ++frames_sent_;
  if (drop_remaining_ > 0) {
    --drop_remaining_;
    return SendResult::ok;  // lost on the wire: the sender cannot tell
  }
  if (count_ == kQueueDepth) {  // receiver did not keep up: oldest reply is overwritten
    head_ = (head_ + 1) % kQueueDepth;
    --count_;
  }
  const std::size_t slot = (head_ + count_) % kQueueDepth;
  std::memcpy(queue_[slot].data(), frame.data(), frame.size());
  sizes_[slot] = frame.size();
  if (!segment_.process(std::span<std::uint8_t>(queue_[slot].data(), frame.size()))) return SendResult::ok;
  if (drop_replies_remaining_ > 0) {
    --drop_replies_remaining_;
    return SendResult::ok;
  }
  if (hold_next_) {
    hold_next_ = false;
    std::memcpy(held_.data(), queue_[slot].data(), frame.size());
    held_size_ = frame.size();
    return SendResult::ok;
  }
  ++count_;
  return SendResult::ok;
}

void InProcessLink::release_held_reply() {
  if (held_size_ == 0) return;
  if (count_ == kQueueDepth) --count_;  // full: the newest queued reply makes room
  head_ = (head_ + kQueueDepth - 1) % kQueueDepth;
  std::memcpy(queue_[head_].data(), held_.data(), held_size_);
  sizes_[head_] = held_size_;
  ++count_;
  held_size_ = 0;
}

int InProcessLink::receive(std::span<std::uint8_t> buffer, std::int64_t /*deadline_ns*/) {
  if (!up_) return -1;
  if (count_ == 0) return 0;
  const std::size_t n = sizes_[head_];
  if (n > buffer.size()) {  // cannot happen with kMaxFrameBytes buffers; drop rather than overflow
    head_ = (head_ + 1) % kQueueDepth;
    --count_;
    return 0;
  }
  std::memcpy(buffer.data(), queue_[head_].data(), n);
  head_ = (head_ + 1) % kQueueDepth;
  --count_;
  return static_cast<int>(n);
}

}  // namespace rt::bus::ethercat
