#pragma once
/// @file
/// The abort envelope and the envelope guard that every excitation method shares (realtime safe:
/// fixed size, no allocation, nothing throws).
///
/// Each cycle the generator hands over the measured positions and the current demands after its
/// excitation was added. `EnvelopeGuard::watch` finds the largest |y_c| and |u_c| (a NaN sticks and
/// counts as outside: no comparison with it holds) and judges the cycle:
///   displacement_abort  |y_c| > displacement_limit_m on a sensor channel
///   current_abort       |u_c| > current_limit_a on a current demand
///   back_off            above `envelope_guard` × either envelope while the caller may still lower
///                       its amplitude; resting after a back-off (one ramp + settle), only a response
///                       still growing, half-way from the level that triggered to the envelope,
///                       backs off again — a lightly damped mode driven far above the envelope's
///                       worth still rings up after one halving
///   inside              otherwise
/// At most kMaxBackoffs per measurement (amplitude ÷ 64); after that only the abort envelope remains.

#include <array>
#include <cstdint>

#include "rt/excite/excitation_run.hpp"

namespace rt::excite {

inline constexpr int kMaxBackoffs = 6;   ///< guard back-offs per measurement

/// Measured values of one cycle (the loop's decoded inputs and the controller's demands).
struct CycleSignals {
  std::array<double, 5> position_m{};   ///< x_D, y_D, x_ND, y_ND, z
  std::array<double, 5> current_a{};    ///< demands i_x D, i_y D, i_x ND, i_y ND, i_z (in: controller; out: + excitation)
};

struct EnvelopeLimits {
  double displacement_limit_m = 60e-6;
  double current_limit_a = 8.0;
  double envelope_guard = 0.8;   ///< fraction of either envelope above which the amplitude backs off (1 = never)
};

enum class EnvelopeVerdict : std::uint8_t { inside, back_off, displacement_abort, current_abort };

/// The largest values of one cycle and where they were.
struct CyclePeaks {
  double displacement_m = 0.0;
  double current_a = 0.0;
  int displacement_channel = 0;
  int current_channel = 0;
  /// max(|y|/displacement limit, |u|/current limit): the fraction of the envelope this cycle used.
  double envelope_used = 0.0;
};

class EnvelopeGuard {
 public:
  void configure(const EnvelopeLimits& limits) noexcept { limits_ = limits; }
  const EnvelopeLimits& limits() const noexcept { return limits_; }
  /// A new measurement (frequency point or block): back-off count and rest cleared.
  void reset() noexcept {
    backoffs_ = 0;
    rest_samples_ = 0;
  }

  /// Judges one cycle. `may_back_off`: the caller is exciting and still above its minimum amplitude.
  EnvelopeVerdict watch(const CycleSignals& signals, bool may_back_off, CyclePeaks& peaks) const noexcept;
  /// Books a back-off the caller made: it rests `rest_samples` (its ramp + settle) before the plain
  /// guard level applies again.
  void backed_off(double envelope_used, std::uint32_t rest_samples) noexcept;
  /// Once per cycle, after `watch`.
  void tick() noexcept {
    if (rest_samples_ > 0) --rest_samples_;
  }
  std::uint8_t backoffs() const noexcept { return backoffs_; }

 private:
  EnvelopeLimits limits_{};
  std::uint8_t backoffs_ = 0;
  std::uint32_t rest_samples_ = 0;   // after a back-off: only a still growing response re-triggers
  double backoff_level_ = 0.0;       // envelope fraction that triggered the last back-off
};

}  // namespace rt::excite
