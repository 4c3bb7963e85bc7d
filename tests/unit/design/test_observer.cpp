// Observer (14), predictor form: error dynamics and the faster-pole rule.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "rt/design/design_error.hpp"
#include "rt/design/observer.hpp"
#include "rt/design/radial_design.hpp"
#include "rt/design/riccati.hpp"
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

// Scalar plant x(k+1) = a x + (u + w), y = x + v: the filter DARE P = a²P − a²P²/(V + P) + W is the
// quadratic P² + (V(1 − a²) − W) P − W V = 0, whose positive root is the stabilising solution;
// L = aP/(V + P) and the error pole a − L = aV/(V + P).
TEST(KalmanObserver, ScalarCaseMatchesTheClosedForm) {
  for (const double a : {0.5, 0.99, 1.2}) {  // stable, slow and unstable plants
    const double sigma_w = 0.3, sigma_v = 0.02;
    const double w = sigma_w * sigma_w, v = sigma_v * sigma_v;
    const double b = v * (1.0 - a * a) - w;
    const double p = (-b + std::sqrt(b * b + 4.0 * w * v)) / 2.0;
    const Eigen::MatrixXd phi = Eigen::MatrixXd::Constant(1, 1, a);
    const Eigen::MatrixXd one = Eigen::MatrixXd::Constant(1, 1, 1.0);
    const auto k = rt::design::design_kalman_observer(phi, one, one, sigma_w, sigma_v);
    EXPECT_NEAR(k.error_covariance(0, 0), p, 1e-12 * p) << "a = " << a;
    EXPECT_NEAR(k.l(0, 0), a * p / (v + p), 1e-12) << "a = " << a;
    EXPECT_NEAR(k.achieved_poles(0).real(), a * v / (v + p), 1e-12) << "a = " << a;
  }
}

// Table 1 model, default noise levels: the returned P must be the limit of the Riccati difference
// equation (the time-varying Kalman filter run to steady state — an independent computation), L
// must be Φ P Cᵀ (V + C P Cᵀ)⁻¹, and the error dynamics Φ − LC stable.
TEST(KalmanObserver, TableOneGainIsTheSteadyStateOfTheRiccatiRecursion) {
  const rt::model::MachineParameters machine;
  const rt::design::RadialDesign design =
      rt::design::design_radial(machine, rt::design::default_request(machine, rt::design::DesignMethod::lqr));
  ASSERT_EQ(design.observer_method, rt::design::ObserverMethod::kalman);
  const Eigen::MatrixXd& phi = design.discrete.phi;
  const Eigen::MatrixXd& gamma = design.discrete.gamma;
  const Eigen::MatrixXd& c = design.discrete.c;
  const double sigma_w = design.request.observer_process_noise_a, sigma_v = design.request.observer_sensor_noise_m;
  const Eigen::MatrixXd w = sigma_w * sigma_w * gamma * gamma.transpose();
  const Eigen::MatrixXd v = sigma_v * sigma_v * Eigen::MatrixXd::Identity(4, 4);
  Eigen::MatrixXd p = w;
  for (int k = 0; k < 3000; ++k) {  // error poles |z| ≤ 0.95: converged to rounding long before
    const Eigen::MatrixXd gain = phi * p * c.transpose() * (v + c * p * c.transpose()).inverse();
    p = phi * p * phi.transpose() + w - gain * c * p * phi.transpose();
    p = 0.5 * (p + p.transpose()).eval();
  }
  const Eigen::MatrixXd& p_dare = design.observer_error_covariance;
  EXPECT_LT((p - p_dare).norm() / p_dare.norm(), 1e-8);
  const Eigen::MatrixXd l_formula = phi * p_dare * c.transpose() * (v + c * p_dare * c.transpose()).inverse();
  EXPECT_LT((design.l - l_formula).norm() / l_formula.norm(), 1e-9);
  EXPECT_LT(rt::design::dare_relative_residual(phi.transpose(), c.transpose(), w, v, p_dare), 1e-9);
  EXPECT_LT(design.observer_dare_relative_residual, 1e-10);
  EXPECT_LT(design.observer_spectral_radius, 1.0);
  // Faster than the state-feedback loop's slowest pole, like the paper's observer, but much slower
  // than the 10x pole-placement observer (which the twin's bending mode does not tolerate).
  EXPECT_LT(design.observer_spectral_radius, design.spectral_radius);
  EXPECT_GT(design.observer_spectral_radius, 0.9);
}

// The reason for the Kalman default: L is a continuous function of the design inputs. m_n enters
// only the controller weights and the numerical scaling, so a few-ulp change must move L by rounding
// only (KNV placement once returned a different L for m_n one ulp off 25 µm).
TEST(KalmanObserver, GainDoesNotJumpWhenMnChangesByAnUlp) {
  const rt::model::MachineParameters machine;
  auto request = rt::design::default_request(machine, rt::design::DesignMethod::lqr);
  request.max_output_deviation_m = 2.5e-05;
  const Eigen::MatrixXd l0 = rt::design::design_radial(machine, request).l;
  double m_n = 2.5e-05;
  for (int ulps = 1; ulps <= 4; ++ulps) {
    m_n = std::nextafter(m_n, 0.0);
    request.max_output_deviation_m = m_n;
    const Eigen::MatrixXd l = rt::design::design_radial(machine, request).l;
    EXPECT_LT((l - l0).norm() / l0.norm(), 1e-9) << ulps << " ulps";
  }
}

TEST(KalmanObserver, InvalidNoiseAndUndetectableModesAreReported) {
  const Eigen::MatrixXd phi = (Eigen::MatrixXd(2, 2) << 1.1, 0.0, 0.0, 0.5).finished();
  const Eigen::MatrixXd gamma = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::MatrixXd c = (Eigen::MatrixXd(1, 2) << 0.0, 1.0).finished();  // cannot see the unstable mode
  try {
    (void)rt::design::design_kalman_observer(phi, gamma, c, 1.0, 1.0);
    FAIL();
  } catch (const rt::design::DesignError& error) {
    EXPECT_EQ(error.code(), rt::design::DesignErrorCode::not_detectable) << error.what();
    EXPECT_EQ(error.field(), "observer");
  }
  const Eigen::MatrixXd c_ok = (Eigen::MatrixXd(1, 2) << 1.0, 1.0).finished();
  for (const double bad : {0.0, -1.0, std::nan("")}) {
    try {
      (void)rt::design::design_kalman_observer(phi, gamma, c_ok, bad, 1.0);
      FAIL();
    } catch (const rt::design::DesignError& error) {
      EXPECT_EQ(error.field(), "observer_process_noise_a");
    }
    try {
      (void)rt::design::design_kalman_observer(phi, gamma, c_ok, 1.0, bad);
      FAIL();
    } catch (const rt::design::DesignError& error) {
      EXPECT_EQ(error.field(), "observer_sensor_noise_m");
    }
  }
}

}  // namespace
