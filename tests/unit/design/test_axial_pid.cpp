#include <gtest/gtest.h>

#include <cmath>

#include "rt/design/axial_pid.hpp"
#include "rt/design/design_error.hpp"
#include "rt/design/gain_set_conversion.hpp"

namespace {

TEST(AxialPid, IdealLoopHasTheTriplePole) {
  rt::model::AxialBearingParameters axial;
  rt::design::AxialPidRequest request;
  request.bandwidth_rad_s = 300.0;
  request.derivative_filter_ratio = 1000.0;  // nearly ideal derivative
  const auto d = rt::design::design_axial_pid(axial, request);
  // m s³ + K_i k_d s² + (K_i k_p − K_x) s + K_i k_i = m (s + 300)³
  const double m = axial.mass_kg, kx = axial.position_stiffness_n_per_m, ki = axial.current_stiffness_n_per_a;
  EXPECT_NEAR(ki * d.k_d_a_s_per_m / m, 900.0, 1e-9);
  EXPECT_NEAR((ki * d.k_p_a_per_m - kx) / m, 3 * 300.0 * 300.0, 1e-6);
  EXPECT_NEAR(ki * d.k_i_a_per_m_s / m, 300.0 * 300.0 * 300.0, 1e-3);
  // With τ_d = 1/(1000 ω) the filter pole sits near −1/τ_d and the triple pole splits (a triple
  // root moves by ~ (perturbation)^(1/3)): three poles within 20 % of −300.
  int near = 0, far = 0;
  for (const auto& pole : d.closed_loop_poles) {
    near += std::abs(pole + 300.0) < 60.0 ? 1 : 0;
    far += std::abs(pole + 1.0 / d.derivative_filter_s) < 0.01 / d.derivative_filter_s ? 1 : 0;
  }
  EXPECT_EQ(near, 3);
  EXPECT_EQ(far, 1);
}

TEST(AxialPid, DefaultsAreStableAndConvert) {
  rt::model::AxialBearingParameters axial;
  const auto d = rt::design::design_axial_pid(axial);
  EXPECT_NEAR(d.request.bandwidth_rad_s, 2.0 * std::sqrt(axial.position_stiffness_n_per_m / axial.mass_kg), 1e-9);
  for (const auto& pole : d.closed_loop_poles) EXPECT_LT(pole.real(), 0.0);
  const auto gains = rt::design::to_axial_pid_gains(d, 50e-6);
  EXPECT_DOUBLE_EQ(gains.k_p_a_per_m, d.k_p_a_per_m);
  EXPECT_DOUBLE_EQ(gains.derivative_filter_s, 1.0 / (10.0 * d.request.bandwidth_rad_s));
  EXPECT_DOUBLE_EQ(gains.sample_time_s, 50e-6);
}

TEST(AxialPid, ErrorPaths) {
  rt::model::AxialBearingParameters axial;
  rt::design::AxialPidRequest request;
  request.bandwidth_rad_s = 10.0;  // slower than the unstable pole
  EXPECT_THROW((void)rt::design::design_axial_pid(axial, request), rt::design::DesignError);
  request = {};
  request.derivative_filter_ratio = 1.0;
  EXPECT_THROW((void)rt::design::design_axial_pid(axial, request), rt::design::DesignError);
  axial.mass_kg = -1.0;
  EXPECT_THROW((void)rt::design::design_axial_pid(axial), std::invalid_argument);
  EXPECT_THROW((void)rt::design::to_axial_pid_gains(rt::design::AxialPidDesign{}, 0.0), rt::design::DesignError);
}

}  // namespace
