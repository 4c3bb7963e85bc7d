#pragma once
/// @file
/// Pre-trigger recorder: keeps the last `pre_samples` full-rate samples and, on a trigger (a trip or
/// a backup-bearing contact), freezes them together with the `post_samples` that follow, so every
/// touchdown can be stored and reviewed.
///
/// Realtime side (`record`) never copies history and never allocates: each capture slot is itself a
/// circular buffer of pre + post samples that the loop writes into directly; a trigger only marks the
/// position, and after the post window the slot is frozen and recording moves on to a free slot. The
/// consumer (`collect`) copies a frozen slot out in time order and releases it. If every slot is frozen
/// and not yet collected, recording pauses and further triggers are counted as missed.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "rt/telemetry/sample.hpp"

namespace rt::telemetry {

/// Why a capture was frozen.
enum class TriggerCause : std::uint8_t { none = 0, trip = 1, backup_contact = 2, manual = 3 };
const char* to_string(TriggerCause cause);

/// Metadata of one frozen capture.
struct CaptureInfo {
  TriggerCause cause = TriggerCause::none;
  std::uint64_t trigger_cycle = 0;   ///< loop cycle of the trigger
  double trigger_time_s = 0.0;       ///< loop time of the trigger, s
  std::size_t pre_samples = 0;       ///< samples before the trigger in this capture
  std::size_t post_samples = 0;      ///< samples from the trigger on (inclusive)
  std::uint64_t sequence = 0;        ///< 1, 2, ... in trigger order
};

class PretriggerRecorder {
 public:
  /// @param pre_samples  history kept before a trigger (e.g. 6000 = 300 ms at 20 kHz)
  /// @param post_samples samples recorded from the trigger on (e.g. 2000 = 100 ms)
  /// @param slots        captures that can wait for collection (≥ 2)
  PretriggerRecorder(std::size_t pre_samples, std::size_t post_samples, std::size_t slots = 3);
  PretriggerRecorder(const PretriggerRecorder&) = delete;
  PretriggerRecorder& operator=(const PretriggerRecorder&) = delete;

  /// Realtime side, once per cycle. `trigger` != none starts a capture at this sample unless one is
  /// already collecting its post window (then it belongs to that capture). Wait-free, no allocation.
  void record(const Sample& sample, TriggerCause trigger) noexcept;

  /// Consumer side: copies the oldest frozen capture (time order) into `out`, fills `info`, frees the
  /// slot. Returns false when none is frozen. Allocates (outside the loop).
  bool collect(std::vector<Sample>& out, CaptureInfo& info);

  /// Number of captures frozen so far.
  std::uint64_t captures() const noexcept { return captures_.load(std::memory_order_relaxed); }
  /// Triggers that could not be captured because every slot was waiting for collection.
  std::uint64_t missed() const noexcept { return missed_.load(std::memory_order_relaxed); }
  std::size_t pre_samples() const noexcept { return pre_; }
  std::size_t post_samples() const noexcept { return post_; }

 private:
  enum SlotState : int { kFree = 0, kRecording = 1, kFrozen = 2 };
  struct Slot {
    std::unique_ptr<Sample[]> data;
    std::size_t write = 0;         // next write index in [0, size)
    std::size_t filled = 0;        // valid samples (≤ size)
    bool triggered = false;
    std::size_t post_written = 0;
    CaptureInfo info;
    std::atomic<int> state{kFree};
  };
  bool start_recording_slot() noexcept;

  std::size_t pre_;
  std::size_t post_;
  std::size_t size_;
  std::unique_ptr<Slot[]> slots_;
  std::size_t slot_count_;
  std::size_t active_ = 0;
  bool have_active_ = false;
  std::uint64_t sequence_ = 0;
  std::atomic<std::uint64_t> captures_{0};
  std::atomic<std::uint64_t> missed_{0};
};

}  // namespace rt::telemetry
