// Observer (14), predictor form: error dynamics and the faster-pole rule.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "rt/design/design_error.hpp"
#include "rt/design/observer.hpp"
#include "rt/model/discretisation.hpp"
#include "rt/model/radial_model.hpp"

namespace {

using Complex = std::complex<double>;

TEST(Observer, FasterPolesAreZToTheFactor) {
  Eigen::VectorXcd poles(5);
  poles << Complex(0.98, 0.01), Complex(0.98, -0.01), Complex(0.99, 0), Complex(0.7, 0), Complex(0.999, 0);
  const auto faster = rt::design::faster_observer_poles(poles, 10.0, 3);
  ASSERT_EQ(faster.size(), 3u);
  // Fastest first: 0.7 (real), then the pair 0.98±0.01j.
  EXPECT_NEAR(faster[0].real(), std::pow(0.7, 10), 1e-15);
  const Complex expected = std::pow(Complex(0.98, 0.01), 10.0);
  EXPECT_NEAR(std::abs(faster[1] - expected), 0.0, 1e-14);
  EXPECT_NEAR(std::abs(faster[2] - std::conj(expected)), 0.0, 1e-14);
  // Continuous-time meaning: ln(z_o) = factor·ln(z).
  EXPECT_NEAR(std::log(faster[0].real()), 10.0 * std::log(0.7), 1e-12);
  EXPECT_THROW((void)rt::design::faster_observer_poles(poles, -1.0, 3), rt::design::DesignError);
  Eigen::VectorXcd negative(1);
  negative << Complex(-0.5, 0);
  EXPECT_THROW((void)rt::design::faster_observer_poles(negative, 10.0, 1), rt::design::DesignError);
}

TEST(Observer, EstimationErrorFollowsTheDesignedDynamics) {
  const auto model = rt::model::build_radial_model(rt::model::MachineParameters{});
  const auto d = rt::model::discretise_zoh(model.continuous, 50e-6);
  std::vector<Complex> poles;
  for (int i = 0; i < 12; ++i) poles.emplace_back(0.5 + 0.02 * i, 0.0);
  // Scale states and outputs (currents A, positions 25 µm, velocities 25 µm·240/s) as the design does.
  Eigen::VectorXd dx(12);
  dx << Eigen::VectorXd::Constant(4, 2.0), Eigen::VectorXd::Constant(4, 25e-6), Eigen::VectorXd::Constant(4, 6e-3);
  const Eigen::MatrixXd phi_s = dx.cwiseInverse().asDiagonal() * d.phi * dx.asDiagonal();
  const Eigen::MatrixXd c_s = d.c * dx.asDiagonal() / 25e-6;
  const auto observer = rt::design::design_observer(phi_s, c_s, poles);
  EXPECT_LT(observer.max_pole_error, 1e-8);
  const Eigen::MatrixXd l = dx.asDiagonal() * observer.l / 25e-6;
  // Simulate plant and estimator (14) side by side with an arbitrary input: the error obeys
  // e(k+1) = (Φ − LC) e(k) and vanishes.
  Eigen::VectorXd x = Eigen::VectorXd::Zero(12), x_hat = Eigen::VectorXd::Zero(12);
  x.segment(4, 4) << 10e-6, -5e-6, 3e-6, 8e-6;
  const Eigen::MatrixXd error_map = d.phi - l * d.c;
  Eigen::VectorXd e_predicted = x - x_hat;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector4d u(0.1 * std::sin(0.01 * k), 0.2, -0.1, 0.05 * k / 200.0);
    const Eigen::VectorXd y = d.c * x;
    x_hat = d.phi * x_hat + d.gamma * u + l * (y - d.c * x_hat);
    x = d.phi * x + d.gamma * u;
    e_predicted = error_map * e_predicted;
    EXPECT_LT((x - x_hat - e_predicted).norm(), 1e-9 * (1.0 + x.norm()));
  }
  EXPECT_LT((x - x_hat).segment(4, 4).norm(), 1e-6 * 10e-6);
}

TEST(Observer, UnobservableModeIsReported) {
  const Eigen::MatrixXd phi = Eigen::MatrixXd::Identity(2, 2) * 0.9;
  Eigen::MatrixXd c(1, 2);
  c << 1, 0;
  try {
    (void)rt::design::design_observer(phi, c, {{0.1, 0}, {0.2, 0}});
    FAIL();
  } catch (const rt::design::DesignError& error) {
    EXPECT_EQ(error.code(), rt::design::DesignErrorCode::not_detectable) << error.what();
    EXPECT_EQ(error.field(), "observer_poles");
  }
  EXPECT_THROW((void)rt::design::design_observer(phi, Eigen::MatrixXd::Identity(2, 2), {{1.1, 0}, {0.2, 0}}),
               rt::design::DesignError);
}

}  // namespace
