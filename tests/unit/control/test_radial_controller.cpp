#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include <Eigen/Dense>

#include "rt/control/axial_pid.hpp"
#include "rt/control/radial_controller.hpp"

using namespace rt::control;

namespace {
// A random but well-scaled gain set (sizes n × ...), fixed seed.
RadialGainSet random_gains(int n, unsigned seed, double scale = 0.1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto fill = [&](auto& m, int r, int c, double s) {
    m.resize(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) m(i, j) = s * u(rng);
  };
  RadialGainSet g;
  g.n_states = n;
  fill(g.phi, n, n, scale);
  for (int i = 0; i < n; ++i) g.phi(i, i) += 0.9;
  fill(g.gamma, n, 4, scale);
  fill(g.c, 4, n, 1.0);
  fill(g.k, 4, n, 1.0);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) g.k_i(i, j) = (i == j ? 2.0 : 0.0) + 0.1 * u(rng);
  fill(g.l, n, 4, scale);
  g.integrator_gain_s = 1.0;
  return g;
}
}  // namespace

TEST(RadialController, MatchesEquations13And14ComputedIndependently) {
  const int n = 7;
  const RadialGainSet g = random_gains(n, 3);
  RadialController ctl;
  ctl.set_current_limit(1e9);
  ASSERT_TRUE(ctl.load(g).ok);
  // Reference implementation with plain dynamic matrices.
  Eigen::MatrixXd phi = g.phi, gamma = g.gamma, c = g.c, k = g.k, l = g.l;
  Eigen::MatrixXd ki = g.k_i;
  Eigen::VectorXd xh = Eigen::VectorXd::Zero(n), xi = Eigen::VectorXd::Zero(4), u = Eigen::VectorXd::Zero(4);
  std::mt19937 rng(11);
  std::normal_distribution<double> nd(0.0, 1e-4);
  RadialVector applied = RadialVector::Zero();
  for (int step = 0; step < 50; ++step) {
    RadialVector y, r;
    for (int i = 0; i < 4; ++i) {
      y(i) = nd(rng);
      r(i) = 0.1 * nd(rng);
    }
    // (12)-(14): x_I += g(y − r); x̂ ← Φx̂ + Γu + L(y − Cx̂); u = −Kx̂ − K_I x_I
    Eigen::VectorXd innov = Eigen::VectorXd(y) - c * xh;
    xi += g.integrator_gain_s * (Eigen::VectorXd(y) - Eigen::VectorXd(r));
    xh = phi * xh + gamma * u + l * innov;
    u = -k * xh - ki * xi;
    const RadialVector out = ctl.update(y, r, applied);
    applied = out;
    for (int i = 0; i < 4; ++i) ASSERT_NEAR(out(i), u(i), 1e-12 * (1.0 + std::abs(u(i)))) << "step " << step;
  }
}

TEST(RadialController, SaturatesPerEndMagnitudeKeepingDirectionAndHoldsIntegrator) {
  RadialGainSet g = random_gains(4, 5);
  g.k.setZero();
  g.k_i = Eigen::Matrix4d::Identity() * 1.0;
  RadialController ctl;
  ctl.set_current_limit(2.0);
  ASSERT_TRUE(ctl.load(g).ok);
  RadialVector y;
  y << 3.0, -4.0, 0.1, 0.0;  // integrator of D end jumps to (3, −4) → |u_D| = 5 > 2
  const RadialVector r = RadialVector::Zero();
  RadialVector u = ctl.update(y, r, RadialVector::Zero());
  EXPECT_TRUE(ctl.saturated());
  EXPECT_NEAR(std::hypot(u(0), u(1)), 2.0, 1e-12);
  EXPECT_NEAR(u(0) / u(1), 3.0 / -4.0, 1e-12);
  EXPECT_NEAR(u(2), -0.1, 1e-12);  // ND end not limited
  const RadialVector xi = ctl.integrator();
  ctl.update(y, r, u);  // saturated: integrator held (conditional integration)
  EXPECT_EQ(ctl.integrator(), xi);
}

TEST(RadialController, BumplessSwitchKeepsOutputContinuous) {
  RadialController ctl;
  ctl.set_current_limit(1e9);
  ASSERT_TRUE(ctl.load(random_gains(6, 1)).ok);
  RadialVector applied = RadialVector::Zero();
  RadialVector y;
  y << 1e-5, -2e-5, 3e-6, 1e-6;
  for (int i = 0; i < 20; ++i) applied = ctl.update(y, RadialVector::Zero(), applied);
  const RadialVector before = ctl.output();
  const RadialGainSet other = random_gains(6, 2);
  ASSERT_TRUE(ctl.switch_gains(other).ok);
  // The output the new gains would produce from the carried-over state equals the last output.
  const RadialVector implied = -(other.k * ctl.estimate()) - other.k_i * ctl.integrator();
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(implied(i), before(i), 1e-9 * (1.0 + std::abs(before(i))));
  // Different state count: keeps the leading states.
  ASSERT_TRUE(ctl.switch_gains(random_gains(9, 4)).ok);
  EXPECT_EQ(ctl.estimate().size(), 9);
}

TEST(RadialController, RejectsInvalidGainSetsNamingTheFieldAndChangesNothing) {
  RadialController ctl;
  const RadialGainSet good = random_gains(5, 9);
  ASSERT_TRUE(ctl.load(good).ok);
  RadialGainSet bad = good;
  bad.l.resize(4, 4);
  GainCheck r = ctl.switch_gains(bad);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(std::string(r.reason).find("l must be"), std::string::npos);
  bad = good;
  bad.phi(1, 1) = std::nan("");
  r = ctl.load(bad);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(std::string(r.reason).find("phi"), std::string::npos);
  bad = good;
  bad.n_states = 0;
  EXPECT_FALSE(validate(bad).ok);
  bad = good;
  bad.sample_time_s = -1.0;
  EXPECT_NE(std::string(validate(bad).reason).find("sample_time_s"), std::string::npos);
  EXPECT_EQ(ctl.gains().n_states, 5);
  EXPECT_TRUE(ctl.gains().phi.isApprox(good.phi));
}

// Axial PID on the point mass (11), m z̈ = K_x z + K_i i, with the pole-placement tuning
// k_d = 3mω/K_i, k_p = (3mω² + K_x)/K_i, k_i = mω³/K_i (triple pole at −ω): the discrete loop must
// settle from the stop at −0.3 mm to 0 with the closed-form time scale (a few 1/ω).
TEST(AxialPid, StabilisesPointMassWithClosedFormGains) {
  const double m = 11.65, kx = 1.5e5, ki = 40.0, ts = 50e-6;
  const double w = 2.0 * std::sqrt(kx / m);
  AxialPidGains g;
  g.k_d_a_s_per_m = 3.0 * m * w / ki;
  g.k_p_a_per_m = (3.0 * m * w * w + kx) / ki;
  g.k_i_a_per_m_s = m * w * w * w / ki;
  g.derivative_filter_s = 1.0 / (10.0 * w);
  g.sample_time_s = ts;
  AxialPid pid;
  pid.set_current_limit(1e3);
  ASSERT_EQ(pid.set_gains(g), nullptr);
  double z = -0.3e-3, v = 0.0;
  double max_abs_late = 0.0;
  const int n = static_cast<int>(0.3 / ts);
  for (int k = 0; k < n; ++k) {
    const double i = pid.update(z, 0.0);
    const int sub = 10;
    for (int s = 0; s < sub; ++s) {
      const double a = (kx * z + ki * i) / m;
      v += a * ts / sub;
      z += v * ts / sub;
    }
    if (k * ts > 20.0 / w) max_abs_late = std::max(max_abs_late, std::abs(z));
  }
  EXPECT_LT(max_abs_late, 3e-6);  // settled within 20/ω ≈ 89 ms to < 1% of the initial offset
  EXPECT_NEAR(pid.output(), 0.0, 1e-3);  // no steady current needed axially
}

TEST(AxialPid, OutputLimitedAndIntegratorHeldInSaturation) {
  AxialPidGains g;
  g.k_p_a_per_m = 1e5;
  g.k_i_a_per_m_s = 1e7;
  g.sample_time_s = 50e-6;
  AxialPid pid;
  pid.set_current_limit(2.0);
  ASSERT_EQ(pid.set_gains(g), nullptr);
  for (int k = 0; k < 1000; ++k) EXPECT_LE(std::abs(pid.update(-1e-3, 0.0)), 2.0);
  EXPECT_TRUE(pid.saturated());
  // Without windup the output leaves saturation as soon as the error reverses.
  const double u = pid.update(1e-5, 0.0);
  EXPECT_LT(u, 2.0);
  g.derivative_filter_s = -1.0;
  EXPECT_NE(std::string(pid.set_gains(g)).find("derivative_filter_s"), std::string::npos);
}
