// ZOH discretisation and integral augmentation against closed forms and the Octave reference.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/reference_cases.hpp"
#include "rt/model/discretisation.hpp"
#include "rt/model/radial_model.hpp"

namespace {

TEST(Zoh, FirstOrderLagClosedForm) {
  rt::model::ContinuousStateSpace ss{Eigen::MatrixXd::Constant(1, 1, -50.0), Eigen::MatrixXd::Constant(1, 1, 50.0),
                                     Eigen::MatrixXd::Ones(1, 1)};
  const auto d = rt::model::discretise_zoh(ss, 0.01);
  EXPECT_NEAR(d.phi(0, 0), std::exp(-0.5), 1e-15);
  EXPECT_NEAR(d.gamma(0, 0), 1.0 - std::exp(-0.5), 1e-15);
}

TEST(Zoh, DoubleIntegratorClosedForm) {
  Eigen::MatrixXd a(2, 2);
  a << 0, 1, 0, 0;
  Eigen::MatrixXd b(2, 1);
  b << 0, 1;
  const double t = 0.2;
  const auto d = rt::model::discretise_zoh({a, b, Eigen::MatrixXd::Identity(2, 2)}, t);
  EXPECT_NEAR(d.phi(0, 1), t, 1e-15);
  EXPECT_NEAR(d.gamma(0, 0), t * t / 2, 1e-15);
  EXPECT_NEAR(d.gamma(1, 0), t, 1e-15);
}

TEST(Zoh, MatchesOctaveForTheFullModel) {
  const auto ref = test_support::reference_case("lqr_bryson_table1");
  const Eigen::MatrixXd a_ref = test_support::matrix(ref["inputs"]["A"]);
  const Eigen::MatrixXd b_ref = test_support::matrix(ref["inputs"]["B"]);
  const Eigen::MatrixXd c_ref = test_support::matrix(ref["inputs"]["C"]);
  // Our model of Table 1 is the same continuous system the reference used.
  const auto model = rt::model::build_radial_model(rt::model::MachineParameters{});
  EXPECT_LT((model.continuous.a - a_ref).norm(), 1e-9 * a_ref.norm());
  EXPECT_LT((model.continuous.b - b_ref).norm(), 1e-12 * b_ref.norm());
  EXPECT_LT((model.continuous.c - c_ref).norm(), 1e-14);
  const auto d = rt::model::discretise_zoh(model.continuous, ref["inputs"]["Ts"].get<double>());
  const Eigen::MatrixXd phi_ref = test_support::matrix(ref["expected"]["Phi"]);
  const Eigen::MatrixXd gamma_ref = test_support::matrix(ref["expected"]["Gamma"]);
  EXPECT_LT((d.phi - phi_ref).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((d.gamma - gamma_ref).cwiseAbs().maxCoeff() / gamma_ref.cwiseAbs().maxCoeff(), 1e-12);
  const auto aug = rt::model::augment_with_integrators(d, 1.0);
  const Eigen::MatrixXd phi_a_ref = test_support::matrix(ref["inputs"]["Phi_a"]);
  const Eigen::MatrixXd gamma_a_ref = test_support::matrix(ref["inputs"]["Gamma_a"]);
  EXPECT_LT((aug.phi_a - phi_a_ref).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((aug.gamma_a - gamma_a_ref).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Augmentation, StructureOfEquationTwelve) {
  rt::model::DiscreteStateSpace d{Eigen::MatrixXd::Identity(3, 3) * 0.9, Eigen::MatrixXd::Ones(3, 2),
                                  Eigen::MatrixXd::Ones(2, 3), 1e-3};
  const auto aug = rt::model::augment_with_integrators(d, 1e-3);
  EXPECT_EQ(aug.phi_a.rows(), 5);
  EXPECT_DOUBLE_EQ(aug.phi_a(3, 0), 1e-3);
  EXPECT_DOUBLE_EQ(aug.phi_a(4, 4), 1.0);
  EXPECT_EQ(aug.phi_a.topRightCorner(3, 2).norm(), 0.0);
  EXPECT_EQ(aug.gamma_a.bottomRows(2).norm(), 0.0);
  EXPECT_DOUBLE_EQ(aug.reference(3, 0), -1e-3);
}

TEST(Zoh, RejectsBadInputNamingTheField) {
  rt::model::ContinuousStateSpace ss{Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Ones(2, 1),
                                     Eigen::MatrixXd::Ones(1, 2)};
  try {
    (void)rt::model::discretise_zoh(ss, -1.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sample_time_s"), std::string::npos);
  }
  ss.b = Eigen::MatrixXd::Ones(3, 1);
  EXPECT_THROW((void)rt::model::discretise_zoh(ss, 1e-3), std::invalid_argument);
  ss.b = Eigen::MatrixXd::Ones(2, 1);
  ss.a(0, 0) = std::nan("");
  EXPECT_THROW((void)rt::model::discretise_zoh(ss, 1e-3), std::invalid_argument);
  rt::model::DiscreteStateSpace d{Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Ones(2, 1),
                                  Eigen::MatrixXd::Ones(1, 2), 1e-3};
  EXPECT_THROW((void)rt::model::augment_with_integrators(d, 0.0), std::invalid_argument);
}

}  // namespace
