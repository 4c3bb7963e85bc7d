#include "rt/telemetry/pretrigger_recorder.hpp"

#include <algorithm>
#include <limits>

namespace rt::telemetry {

const char* to_string(TriggerCause cause) {
  switch (cause) {
    case TriggerCause::none: return "none";
    case TriggerCause::trip: return "trip";
    case TriggerCause::backup_contact: return "backup_contact";
    case TriggerCause::manual: return "manual";
  }
  return "unknown";
}

PretriggerRecorder::PretriggerRecorder(std::size_t pre_samples, std::size_t post_samples, std::size_t slots)
    : pre_(std::max<std::size_t>(pre_samples, 1)),
      post_(std::max<std::size_t>(post_samples, 1)),
      size_(pre_ + post_),
      slots_(std::make_unique<Slot[]>(std::max<std::size_t>(slots, 2))),
      slot_count_(std::max<std::size_t>(slots, 2)) {
  for (std::size_t i = 0; i < slot_count_; ++i) slots_[i].data = std::make_unique<Sample[]>(size_);
  start_recording_slot();
}

bool PretriggerRecorder::start_recording_slot() noexcept {
  for (std::size_t i = 0; i < slot_count_; ++i) {
    Slot& s = slots_[i];
    if (s.state.load(std::memory_order_acquire) == kFree) {
      s.write = 0;
      s.filled = 0;
      s.triggered = false;
      s.post_written = 0;
      s.info = CaptureInfo{};
      s.state.store(kRecording, std::memory_order_relaxed);
      active_ = i;
      have_active_ = true;
      return true;
    }
  }
  have_active_ = false;
  return false;
}

void PretriggerRecorder::record(const Sample& sample, TriggerCause trigger) noexcept {
  if (!have_active_ && !start_recording_slot()) {
    if (trigger != TriggerCause::none) missed_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  Slot& s = slots_[active_];
  if (trigger != TriggerCause::none && !s.triggered) {
    s.triggered = true;
    s.post_written = 0;
    s.info.cause = trigger;
    s.info.trigger_cycle = sample.cycle;
    s.info.trigger_time_s = sample.time_s;
    // Keep at most pre_ samples of history: older ones would be overwritten by the post window.
    s.info.pre_samples = std::min(s.filled, pre_);
    s.info.sequence = ++sequence_;
  }
  s.data[s.write] = sample;
  s.write = (s.write + 1) % size_;
  if (s.filled < size_) ++s.filled;
  if (s.triggered && ++s.post_written >= post_) {
    s.info.post_samples = s.post_written;
    s.state.store(kFrozen, std::memory_order_release);
    captures_.fetch_add(1, std::memory_order_relaxed);
    have_active_ = false;
    start_recording_slot();
  }
}

bool PretriggerRecorder::collect(std::vector<Sample>& out, CaptureInfo& info) {
  Slot* oldest = nullptr;
  std::uint64_t best = std::numeric_limits<std::uint64_t>::max();
  for (std::size_t i = 0; i < slot_count_; ++i) {
    Slot& s = slots_[i];
    if (s.state.load(std::memory_order_acquire) == kFrozen && s.info.sequence < best) {
      best = s.info.sequence;
      oldest = &s;
    }
  }
  if (oldest == nullptr) return false;
  Slot& s = *oldest;
  info = s.info;
  const std::size_t count = s.info.pre_samples + s.info.post_samples;
  out.resize(count);
  // The newest sample is at write-1; the capture is the last `count` samples.
  std::size_t start = (s.write + size_ - count) % size_;
  for (std::size_t k = 0; k < count; ++k) out[k] = s.data[(start + k) % size_];
  s.state.store(kFree, std::memory_order_release);
  return true;
}

}  // namespace rt::telemetry
