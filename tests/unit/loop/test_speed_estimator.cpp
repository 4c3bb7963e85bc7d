// Encoder speed estimate (rt/loop/speed_estimator.hpp): the filter's closed-form response, and no
// subnormal value ever when the rotor stops (a speed of 9e-322 when landed).
#include <gtest/gtest.h>

#include <cmath>

#include "rt/loop/speed_estimator.hpp"

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kCountRad = 2.0 * kPi / 65536.0;
constexpr double kTs = 50e-6, kTau = 0.002;

TEST(SpeedEstimator, FollowsTheFirstOrderStepResponse) {
  rt::loop::SpeedEstimator estimator(kCountRad, kTau, kTs);
  const double omega = 31.4159;  // 300 r/min
  const double alpha = kTs / (kTau + kTs);
  for (int k = 1; k <= 400; ++k) {
    const double value = estimator.update(omega * kTs);
    EXPECT_NEAR(value, omega * (1.0 - std::pow(1.0 - alpha, k)), 1e-9 * omega) << k;
  }
}

TEST(SpeedEstimator, StopsAtExactlyZeroWithoutPassingThroughSubnormals) {
  rt::loop::SpeedEstimator estimator(kCountRad, kTau, kTs);
  for (int k = 0; k < 2000; ++k) (void)estimator.update(31.4159 * kTs);
  int cycles_to_zero = -1;
  for (int k = 0; k < 200000; ++k) {  // 10 s standing still
    const double value = estimator.update(0.0);
    ASSERT_NE(std::fpclassify(value), FP_SUBNORMAL) << "cycle " << k << ": " << value;
    if (value == 0.0 && cycles_to_zero < 0) cycles_to_zero = k;
  }
  EXPECT_EQ(estimator.speed_rad_s(), 0.0);
  // From 31 rad/s to the 4.8e-8 rad/s floor: ln(31.4/4.8e-8)/α ≈ 20.3·41 ≈ 830 cycles (42 ms).
  EXPECT_GT(cycles_to_zero, 700);
  EXPECT_LT(cycles_to_zero, 1000);
  EXPECT_NEAR(estimator.floor_rad_s(), 1e-6 * kCountRad / kTau, 1e-20);
  // One encoder count of motion is still seen after the stop.
  EXPECT_GT(estimator.update(kCountRad), 0.0);
}

}  // namespace
