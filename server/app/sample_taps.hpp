#pragma once
/// @file
/// Extra consumers of the telemetry the rig service's pump drains (orbit windows before an
/// identification, rotation runs). The pump is the loop's only telemetry reader; it hands every
/// batch to the registered taps after the stream hub and the recorder. Taps run on the pump
/// thread, so they must be quick (no blocking I/O besides the store's non-blocking chunk queue).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "rt/telemetry/sample.hpp"

namespace server::app {

class SampleTap {
 public:
  virtual ~SampleTap() = default;
  /// Pump thread. Returns false when the tap is finished (it is then removed).
  virtual bool on_samples(const rt::telemetry::Sample* samples, std::size_t count) = 0;
};

class SampleTaps {
 public:
  void add(std::shared_ptr<SampleTap> tap) {
    std::lock_guard lock(mutex_);
    taps_.push_back(std::move(tap));
  }
  void remove(const SampleTap* tap) {
    std::lock_guard lock(mutex_);
    std::erase_if(taps_, [tap](const auto& t) { return t.get() == tap; });
  }
  /// Pump thread: feeds every tap, drops the finished ones.
  void feed(const rt::telemetry::Sample* samples, std::size_t count) {
    std::vector<std::shared_ptr<SampleTap>> current;
    {
      std::lock_guard lock(mutex_);
      if (taps_.empty()) return;
      current = taps_;
    }
    for (const auto& t : current)
      if (!t->on_samples(samples, count)) remove(t.get());
  }

 private:
  std::mutex mutex_;
  std::vector<std::shared_ptr<SampleTap>> taps_;
};

/// 0-peak radial displacement about the position reference per end over a number of samples
/// taken in state `levitating` from cycle `from_cycle` on (the pump may still be draining older
/// samples, e.g. of the lift-up, when the tap is added).
class OrbitWindowTap final : public SampleTap {
 public:
  OrbitWindowTap(std::size_t samples, std::uint64_t from_cycle, std::uint8_t levitating_state)
      : wanted_(samples), from_cycle_(from_cycle), state_(levitating_state) {}
  bool on_samples(const rt::telemetry::Sample* s, std::size_t n) override {
    std::lock_guard lock(mutex_);
    for (std::size_t k = 0; k < n && seen_ < wanted_; ++k) {
      if (s[k].cycle < from_cycle_ || s[k].state != state_) continue;
      ++seen_;
      const auto& p = s[k].position_m;
      const auto& r = s[k].reference_m;
      peak_[0] = std::max(peak_[0], std::hypot(p[0] - r[0], p[1] - r[1]));
      peak_[1] = std::max(peak_[1], std::hypot(p[2] - r[2], p[3] - r[3]));
    }
    return seen_ < wanted_;
  }
  bool done() const {
    std::lock_guard lock(mutex_);
    return seen_ >= wanted_;
  }
  std::array<double, 2> peaks_m() const {
    std::lock_guard lock(mutex_);
    return peak_;
  }

 private:
  mutable std::mutex mutex_;
  std::size_t wanted_, seen_ = 0;
  std::uint64_t from_cycle_;
  std::uint8_t state_;
  std::array<double, 2> peak_{};
};

}  // namespace server::app
