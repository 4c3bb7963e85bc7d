// The rotation metrics of the commission tool against closed forms: a circular 1× orbit of known
// amplitude and phase, a 1× force current on top of a static (gravity) current, whole revolutions.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "tools/commission/rotation_metrics.hpp"

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTs = 50e-6;

struct Orbit {
  double amplitude_m, phase_rad;   // p_x = A cos(θ + φ), p_y = A sin(θ + φ)
  double current_1x_a, current_phase_rad;  // i_x = B cos(θ + ψ)
  double static_current_y_a;       // i_y = I₀
};

/// `revolutions` whole turns at `omega` sampled every T_s, both ends alike except the ND orbit is
/// scaled by 2. Positions and currents as the loop reports them (dq currents in the rotor frame).
std::vector<rt::telemetry::Sample> record(const Orbit& o, double omega, int revolutions, const rt::loop::LevitationFrame& f) {
  const long n = std::lround(revolutions * 2.0 * kPi / omega / kTs);
  std::vector<rt::telemetry::Sample> out;
  for (long k = 0; k < n; ++k) {
    rt::telemetry::Sample s;
    s.time_s = 1.0 + k * kTs;
    const double theta = std::fmod(0.7 + omega * k * kTs, 2.0 * kPi);  // starts anywhere in the turn
    s.rotor_angle_rad = theta;
    for (int e = 0; e < 2; ++e) {
      const double scale = e == 0 ? 1.0 : 2.0;
      s.position_m[2 * e] = scale * o.amplitude_m * std::cos(theta + o.phase_rad);
      s.position_m[2 * e + 1] = scale * o.amplitude_m * std::sin(theta + o.phase_rad);
      const rt::loop::XyPair xy{o.current_1x_a * std::cos(theta + o.current_phase_rad), o.static_current_y_a};
      const rt::loop::DqPair dq = rt::loop::xy_to_dq(xy, rt::loop::electrical_angle(f, theta));
      s.current_meas_dq_a[e] = {dq.d, dq.q};
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace

TEST(RotationMetrics, CircularOrbitAndOneTimesCurrentOverWholeTurns) {
  const rt::loop::LevitationFrame frame{2, 0.3};
  const Orbit o{2.15e-6, 0.4, 0.12, -1.1, 2.06};
  const double omega = 300.0 * 2.0 * kPi / 60.0;
  const auto m = commission::rotation_metrics(record(o, omega, 5, frame), frame);
  EXPECT_NEAR(m.revolutions, 5.0, 1e-3);
  EXPECT_NEAR(m.mean_speed_rad_s, omega, 1e-6 * omega);
  for (int e = 0; e < 2; ++e) {
    const double a = (e == 0 ? 1.0 : 2.0) * o.amplitude_m;
    const auto& end = m.ends[static_cast<std::size_t>(e)];
    const std::complex<double> x1 = std::polar(a, o.phase_rad);
    // x = A cos(θ+φ) → A e^{jφ}; y = A sin(θ+φ) → −j A e^{jφ}. The sampled sum over whole turns is
    // exact up to the one fractional sample at the end (2e-4 of a turn here).
    EXPECT_NEAR(std::abs(end.position_1x_m[0] - x1), 0.0, 1e-3 * a);
    EXPECT_NEAR(std::abs(end.position_1x_m[1] - std::complex<double>(0, -1) * x1), 0.0, 1e-3 * a);
    EXPECT_NEAR(end.sync_amplitude_m, a, 1e-3 * a);
    EXPECT_NEAR(end.orbit_peak_m, a, 1e-9 * a);
    EXPECT_NEAR(end.position_rms_m[0], a / std::sqrt(2.0), 1e-3 * a);
    EXPECT_NEAR(end.position_half_peak_to_peak_m[1], a, 1e-6 * a);
    const std::complex<double> i1 = std::polar(o.current_1x_a, o.current_phase_rad);
    EXPECT_NEAR(std::abs(end.current_1x_a[0] - i1), 0.0, 1e-3 * o.current_1x_a);
    EXPECT_NEAR(std::abs(end.current_1x_a[1]), 0.0, 1e-3 * o.current_1x_a) << "a static current has no 1x part";
    EXPECT_NEAR(end.current_1x_amplitude_a, o.current_1x_a, 1e-3 * o.current_1x_a);
    EXPECT_NEAR(end.mean_current_a, o.static_current_y_a, 1e-3 * o.current_1x_a);
    // |i|² = B² cos² + I₀² → mean B²/2 + I₀²
    EXPECT_NEAR(end.rms_current_a, std::sqrt(o.current_1x_a * o.current_1x_a / 2 + o.static_current_y_a * o.static_current_y_a), 1e-5);
  }
}

TEST(RotationMetrics, RejectsTooFewSamples) {
  EXPECT_THROW(commission::rotation_metrics({}, {}), std::invalid_argument);
}
