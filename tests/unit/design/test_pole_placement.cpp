// Pole placement: closed forms, the Octave reference, the paper's 16-fold pole, error paths.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "tests/support/reference_cases.hpp"
#include "rt/design/design_error.hpp"
#include "rt/design/pole_placement.hpp"

namespace {

using rt::design::DesignErrorCode;
using rt::design::PlacementMethod;
using Complex = std::complex<double>;

double max_error(const Eigen::VectorXcd& achieved, const std::vector<Complex>& requested) {
  const Eigen::VectorXcd matched = rt::design::match_poles(achieved, requested);
  double worst = 0.0;
  for (std::size_t i = 0; i < requested.size(); ++i) worst = std::max(worst, std::abs(matched(i) - requested[i]));
  return worst;
}

TEST(PolePlacement, SingleInputCanonicalFormClosedForm) {
  // Controller canonical form of z³ + a₂z² + a₁z + a₀: K = [α₀ − a₀ … ] in reversed companion layout.
  Eigen::MatrixXd phi(3, 3);
  phi << 0, 1, 0, 0, 0, 1, -0.5, 0.2, 1.1;  // char. poly z³ − 1.1z² − 0.2z + 0.5
  Eigen::MatrixXd gamma(3, 1);
  gamma << 0, 0, 1;
  const std::vector<Complex> poles = {{0.5, 0.0}, {0.2, 0.3}, {0.2, -0.3}};
  // desired (z − 0.5)(z² − 0.4z + 0.13) = z³ − 0.9z² + 0.33z − 0.065; the last row of Φ − ΓK
  // must be [0.065, −0.33, 0.9], so K = last row of Φ minus that
  Eigen::RowVector3d expected;
  expected << -0.065 - 0.5, 0.33 - (-0.2), -0.9 - (-1.1);
  for (const auto method : {PlacementMethod::schur, PlacementMethod::robust}) {
    const auto result = rt::design::place_poles(phi, gamma, poles, method);
    EXPECT_LT((result.k - expected).norm(), 1e-10) << rt::design::to_string(method) << " " << result.k;
    EXPECT_LT(result.max_pole_error, 1e-10);
  }
}

TEST(PolePlacement, OctaveDistinctRealCaseIsReached) {
  const auto ref = test_support::reference_case("place_distinct_real");
  const Eigen::MatrixXd phi = test_support::matrix(ref["inputs"]["Phi_a"]);
  const Eigen::MatrixXd gamma = test_support::matrix(ref["inputs"]["Gamma_a"]);
  std::vector<Complex> poles;
  for (const auto& p : ref["inputs"]["poles"]) poles.emplace_back(p.get<double>(), 0.0);
  // The raw system is badly scaled (Γ entries from 1e-9 to 0.27); scale states as the design does.
  Eigen::VectorXd dx(16);
  dx << Eigen::VectorXd::Constant(4, 2.0), Eigen::VectorXd::Constant(4, 25e-6),
      Eigen::VectorXd::Constant(4, 25e-6 * 240.0), Eigen::VectorXd::Constant(4, 25e-6);
  const Eigen::MatrixXd phi_s = dx.cwiseInverse().asDiagonal() * phi * dx.asDiagonal();
  const Eigen::MatrixXd gamma_s = dx.cwiseInverse().asDiagonal() * gamma;
  std::vector<Complex> expected;
  for (const auto& p : ref["expected"]["closed_loop_poles"]) expected.emplace_back(p.get<double>(), 0.0);
  for (const auto method : {PlacementMethod::schur, PlacementMethod::robust}) {
    const auto result = rt::design::place_poles(phi_s, gamma_s, poles, method);
    const Eigen::MatrixXd k = result.k * dx.cwiseInverse().asDiagonal();  // back to physical states
    const Eigen::VectorXcd achieved = (phi - gamma * k).eigenvalues();
    // 16 poles 1.5e-3 apart: the robust method reaches them to 1e-7; SB01BD (not optimised for
    // eigenvector conditioning) to about 1e-6.
    EXPECT_LT(max_error(achieved, expected), method == PlacementMethod::robust ? 1e-7 : 2e-6)
        << rt::design::to_string(method);
    EXPECT_GT(result.eigenvector_condition, 1.0);
    EXPECT_TRUE(std::isfinite(result.eigenvector_condition));
  }
}

TEST(PolePlacement, RobustIsBetterConditionedThanSchur) {
  // Random-but-seeded 6-state, 2-input system with distinct poles.
  Eigen::MatrixXd phi(6, 6), gamma(6, 2);
  std::srand(7);
  phi = Eigen::MatrixXd::Random(6, 6) * 0.6;
  gamma = Eigen::MatrixXd::Random(6, 2);
  const std::vector<Complex> poles = {{0.1, 0.0}, {0.2, 0.0}, {-0.3, 0.0}, {0.4, 0.2}, {0.4, -0.2}, {0.05, 0.0}};
  const auto schur = rt::design::place_poles(phi, gamma, poles, PlacementMethod::schur);
  const auto robust = rt::design::place_poles(phi, gamma, poles, PlacementMethod::robust);
  EXPECT_LT(schur.max_pole_error, 1e-8);
  EXPECT_LT(robust.max_pole_error, 1e-8);
  EXPECT_LE(robust.eigenvector_condition, schur.eigenvector_condition * 1.0001);
  const auto automatic = rt::design::place_poles(phi, gamma, poles);
  EXPECT_EQ(automatic.method_used, PlacementMethod::robust);
}

TEST(PolePlacement, RepeatedPoleNeedsSchurAndIsReached) {
  // 8 states, 2 inputs, all poles at 0.5: KNV is refused (multiplicity 8 > rank 2), SB01BD works.
  std::srand(11);
  const Eigen::MatrixXd phi = Eigen::MatrixXd::Random(8, 8) * 0.5 + Eigen::MatrixXd::Identity(8, 8);
  const Eigen::MatrixXd gamma = Eigen::MatrixXd::Random(8, 2);
  const std::vector<Complex> poles(8, {0.5, 0.0});
  try {
    (void)rt::design::place_poles(phi, gamma, poles, PlacementMethod::robust);
    FAIL();
  } catch (const rt::design::DesignError& error) {
    EXPECT_EQ(error.code(), DesignErrorCode::placement_failed);
    EXPECT_NE(std::string(error.what()).find("multiplicity"), std::string::npos);
  }
  const auto result = rt::design::place_poles(phi, gamma, poles);
  EXPECT_EQ(result.method_used, PlacementMethod::schur);
  const Eigen::MatrixXd closed = phi - gamma * result.k;
  // A pole of multiplicity 8 with ≥ 4-long Jordan chains is only determined to about ε^(1/4)…ε^(1/8)
  // by any algorithm; the well-conditioned invariant is the characteristic polynomial: its mean
  // (trace/n) and (A − 0.5 I)^8 ≈ 0.
  EXPECT_NEAR(closed.trace() / 8.0, 0.5, 1e-9);
  Eigen::MatrixXd power = Eigen::MatrixXd::Identity(8, 8);
  for (int i = 0; i < 8; ++i) power = power * (closed - 0.5 * Eigen::MatrixXd::Identity(8, 8));
  EXPECT_LT(power.norm(), 1e-8 * std::pow(closed.norm() + 1.0, 8));
  EXPECT_LT(result.max_pole_error, 0.05);
}

TEST(PolePlacement, ErrorPaths) {
  const Eigen::MatrixXd phi = Eigen::MatrixXd::Identity(2, 2) * 1.1;
  Eigen::MatrixXd gamma(2, 1);
  gamma << 1, 0;
  auto expect_code = [](auto&& call, DesignErrorCode code) {
    try {
      call();
      ADD_FAILURE() << "expected " << rt::design::to_string(code);
    } catch (const rt::design::DesignError& error) {
      EXPECT_EQ(error.code(), code) << error.what();
    }
  };
  expect_code([&] { (void)rt::design::place_poles(phi, gamma, {{0.5, 0}, {0.4, 0}}); }, DesignErrorCode::uncontrollable);
  expect_code([&] { (void)rt::design::place_poles(phi, Eigen::MatrixXd::Identity(2, 2), {{0.5, 0}}); },
              DesignErrorCode::invalid_input);
  expect_code([&] { (void)rt::design::place_poles(phi, Eigen::MatrixXd::Identity(2, 2), {{0.5, 0.1}, {0.4, 0}}); },
              DesignErrorCode::invalid_input);
  expect_code([&] { (void)rt::design::place_poles(phi, Eigen::MatrixXd::Identity(3, 2), {{0.5, 0}, {0.4, 0}}); },
              DesignErrorCode::dimension_mismatch);
  expect_code([&] { (void)rt::design::place_poles(phi, Eigen::MatrixXd::Identity(2, 2), {{std::nan(""), 0}, {0.4, 0}}); },
              DesignErrorCode::non_finite);
}

}  // namespace
