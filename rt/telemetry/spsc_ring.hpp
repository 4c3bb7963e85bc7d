#pragma once
/// @file
/// Bounded single-producer single-consumer lock-free ring.
///
/// The producer (the realtime loop) never blocks: `try_push` returns false when the ring is full and
/// the drop is counted. The consumer drains with `try_pop`. Capacity is fixed at construction (one
/// allocation, outside the cycle). Indices are monotonically increasing 64-bit counters, so full and
/// empty are distinguished without a wasted slot; acquire/release ordering publishes the slot data.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <stdexcept>
#include <type_traits>

namespace rt::telemetry {

template <typename T>
class SpscRing {
  static_assert(std::is_copy_assignable_v<T> && std::is_default_constructible_v<T>,
                "ring elements are copied by value without allocation");

 public:
  /// @param capacity number of elements; rounded up to a power of two (≥ 2).
  explicit SpscRing(std::size_t capacity) {
    if (capacity < 2) capacity = 2;
    std::size_t c = 1;
    while (c < capacity) c <<= 1;
    capacity_ = c;
    mask_ = c - 1;
    slots_ = std::make_unique<T[]>(c);
  }
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  /// Producer side. Returns false (and counts one drop) when full. Wait-free.
  bool try_push(const T& value) noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_cache_ >= capacity_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ >= capacity_) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
    }
    slots_[head & mask_] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Consumer side. Returns false when empty. Wait-free.
  bool try_pop(T& out) noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail == head_cache_) return false;
    }
    out = slots_[tail & mask_];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Consumer side: pops up to `max` elements into `out`, returns how many.
  std::size_t pop_many(T* out, std::size_t max) noexcept {
    std::size_t n = 0;
    while (n < max && try_pop(out[n])) ++n;
    return n;
  }

  std::size_t capacity() const noexcept { return capacity_; }
  /// Approximate fill level (exact when called from either side with the other idle).
  std::size_t size() const noexcept {
    return static_cast<std::size_t>(head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire));
  }
  /// Elements rejected by `try_push` because the ring was full.
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  /// Elements accepted by `try_push` so far.
  std::uint64_t pushed() const noexcept { return head_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::size_t kLine = 64;
  std::size_t capacity_ = 0;
  std::size_t mask_ = 0;
  std::unique_ptr<T[]> slots_;
  alignas(kLine) std::atomic<std::uint64_t> head_{0};  // written by producer
  std::uint64_t tail_cache_ = 0;                       // producer's view of tail
  alignas(kLine) std::atomic<std::uint64_t> tail_{0};  // written by consumer
  std::uint64_t head_cache_ = 0;                       // consumer's view of head
  alignas(kLine) std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace rt::telemetry
