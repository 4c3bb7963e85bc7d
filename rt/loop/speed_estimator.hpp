#pragma once
/// @file
/// Rotor speed from the encoder: a first-order low-pass of the angle difference per cycle,
///   ω̂(k) = ω̂(k−1) + α (Δθ(k)/T_s − ω̂(k−1)),   α = T_s / (τ + T_s)   [rad/s]
/// At standstill Δθ = 0 and ω̂ decays geometrically by (1 − α) per cycle. Without a floor it would
/// run down through the subnormal range (landed rigs showed speed_rad_s = 9e-322) — meaningless,
/// and slow on x86 (subnormal operands take a microcode assist). The floor is far below what the
/// encoder can resolve: 1e-6 of one count per filter time constant, (2π/N)/τ · 1e-6
/// (N = 65536, τ = 2 ms: 4.8e-8 rad/s). Below it the estimate is exactly 0.

#include <cmath>

namespace rt::loop {

class SpeedEstimator {
 public:
  /// `count_rad`: angle of one encoder count; `filter_s`: τ; `sample_time_s`: T_s.
  SpeedEstimator(double count_rad, double filter_s, double sample_time_s)
      : alpha_(sample_time_s / (filter_s + sample_time_s)),
        inverse_sample_time_(1.0 / sample_time_s),
        floor_rad_s_(1e-6 * count_rad / filter_s) {}

  /// `delta_angle_rad`: wrapped angle change since the previous cycle. Returns ω̂ (rad/s).
  double update(double delta_angle_rad) {
    speed_rad_s_ += alpha_ * (delta_angle_rad * inverse_sample_time_ - speed_rad_s_);
    if (std::abs(speed_rad_s_) < floor_rad_s_) speed_rad_s_ = 0.0;
    return speed_rad_s_;
  }
  double speed_rad_s() const { return speed_rad_s_; }
  double floor_rad_s() const { return floor_rad_s_; }
  void reset() { speed_rad_s_ = 0.0; }

 private:
  double alpha_;
  double inverse_sample_time_;
  double floor_rad_s_;
  double speed_rad_s_ = 0.0;
};

}  // namespace rt::loop
