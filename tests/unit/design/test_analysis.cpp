// Closed-loop analysis: separation principle, sensitivity identities, plant response vs the model.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <numbers>

#include "rt/design/analysis.hpp"
#include "rt/design/design_error.hpp"

namespace {

using rt::model::MachineParameters;

class AnalysisTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const MachineParameters p;
    design_ = new rt::design::RadialDesign(
        rt::design::design_radial(p, rt::design::default_request(p, rt::design::DesignMethod::lqr)));
  }
  static void TearDownTestSuite() { delete design_; }
  static rt::design::RadialDesign* design_;
};
rt::design::RadialDesign* AnalysisTest::design_ = nullptr;

TEST_F(AnalysisTest, SeparationPrinciple) {
  const auto analysis = rt::design::analyse_closed_loop(*design_);
  EXPECT_TRUE(analysis.stable);
  ASSERT_EQ(analysis.poles.size(), 28);
  // Every controller pole and every observer pole appears in the full loop.
  auto present = [&](std::complex<double> z) {
    double best = 1.0;
    for (Eigen::Index i = 0; i < analysis.poles.size(); ++i) best = std::min(best, std::abs(analysis.poles(i) - z));
    return best;
  };
  // The four axes make the poles nearly repeated, so single eigenvalues of the 28 × 28 matrix move
  // by ~1e-5; the trace (sum of all poles) is exact to rounding.
  for (Eigen::Index i = 0; i < design_->closed_loop_poles.size(); ++i) EXPECT_LT(present(design_->closed_loop_poles(i)), 1e-4);
  for (Eigen::Index i = 0; i < design_->observer_poles.size(); ++i) EXPECT_LT(present(design_->observer_poles(i)), 1e-4);
  const std::complex<double> sum = design_->closed_loop_poles.sum() + design_->observer_poles.sum();
  EXPECT_NEAR(analysis.closed_loop_matrix.trace(), sum.real(), 1e-9);
}

TEST_F(AnalysisTest, FrequencyResponsesAreConsistent) {
  const std::vector<double> f = {1.0, 10.0, 54.0, 100.0, 750.0, 5000.0};
  const auto points = rt::design::frequency_responses(*design_, f);
  ASSERT_EQ(points.size(), f.size());
  for (const auto& point : points) {
    const Eigen::MatrixXcd identity = Eigen::MatrixXcd::Identity(4, 4);
    // S + T = I, S (I + P H) = I, and the push-through identity P S_i = S P.
    EXPECT_LT((point.sensitivity + point.complementary_sensitivity - identity).norm(), 1e-9);
    EXPECT_LT((point.sensitivity * (identity + point.plant_discrete * point.controller) - identity).norm(), 1e-8);
    EXPECT_LT((point.plant_discrete * point.input_sensitivity - point.sensitivity * point.plant_discrete).norm(),
              1e-9 * point.plant_discrete.norm());
  }
  // Well below Nyquist the ZOH plant approaches the continuous one (half-sample delay e^{−jωT/2}).
  const auto& low = points[1];
  const std::complex<double> delay = std::exp(std::complex<double>(0.0, -std::numbers::pi * 10.0 * 50e-6));
  EXPECT_LT((low.plant_discrete - low.plant_continuous * delay).norm() / low.plant_continuous.norm(), 1e-4);
  // Integral action: |S| small at 1 Hz; peak sensitivity finite and above 1.
  EXPECT_LT(Eigen::JacobiSVD<Eigen::MatrixXcd>(points[0].sensitivity).singularValues()(0), 0.2);
  const double peak = rt::design::peak_sensitivity(points);
  EXPECT_GT(peak, 1.0);
  EXPECT_TRUE(std::isfinite(peak));
}

TEST_F(AnalysisTest, PlantResponseMatchesTheRigidBodyClosedForm) {
  // At 10 Hz, translation x: x_D/i_xD + x_D/i_xND from a pure translation force balance:
  // m s² x = 2K_x x + K_i (i_D + i_ND); with i_D = i_ND = i: x/i = 2K_i/(m s² − 2K_x) times the lag.
  const MachineParameters p;
  const double f = 10.0, w = 2 * std::numbers::pi * f;
  const auto point = rt::design::frequency_responses(*design_, {f}).front();
  const std::complex<double> s(0.0, w);
  const std::complex<double> lag = p.current_loop_bandwidth_rad_s / (s + p.current_loop_bandwidth_rad_s);
  const std::complex<double> expected = lag * 2.0 * p.current_stiffness_n_per_a /
                                        (p.mass_kg * s * s - 2.0 * p.position_stiffness_n_per_m);
  // Equal currents at both ends → pure translation; the D sensor sees x.
  const std::complex<double> got = point.plant_continuous(0, 0) + point.plant_continuous(0, 2);
  EXPECT_LT(std::abs(got - expected) / std::abs(expected), 1e-9);
}

TEST_F(AnalysisTest, BadFrequenciesAreRejected) {
  for (const double f : {0.0, -1.0, 10000.0, std::nan("")}) {
    try {
      (void)rt::design::frequency_responses(*design_, {10.0, f});
      ADD_FAILURE() << f;
    } catch (const rt::design::DesignError& error) {
      EXPECT_EQ(error.field(), "frequencies_hz[1]");
    }
  }
}

}  // namespace
