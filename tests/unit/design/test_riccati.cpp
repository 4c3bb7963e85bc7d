// DARE via SB02OD: closed forms, the Octave reference, invariants, error paths.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>

#include "tests/support/reference_cases.hpp"
#include "rt/design/design_error.hpp"
#include "rt/design/riccati.hpp"

namespace {

using rt::design::DesignErrorCode;

Eigen::MatrixXd scalar(double v) { return Eigen::MatrixXd::Constant(1, 1, v); }

TEST(Dare, ScalarClosedForm) {
  // p = a²p − a²b²p²/(r + b²p) + q  ⇔  b²p² + (r − a²r − qb²)p − qr = 0 (positive root).
  const double a = 1.2, b = 0.5, q = 2.0, r = 0.3;
  const double qa = b * b, qb = r - a * a * r - q * b * b, qc = -q * r;
  const double p_expected = (-qb + std::sqrt(qb * qb - 4 * qa * qc)) / (2 * qa);
  const auto solution = rt::design::solve_dare(scalar(a), scalar(b), scalar(q), scalar(r));
  EXPECT_NEAR(solution.p(0, 0), p_expected, 1e-12 * p_expected);
  EXPECT_NEAR(solution.k(0, 0), b * p_expected * a / (r + b * b * p_expected), 1e-12);
  EXPECT_LT(solution.spectral_radius, 1.0);
}

TEST(Dare, MatchesOctaveDlqrForTheBrysonCase) {
  const auto ref = test_support::reference_case("lqr_bryson_table1");
  const Eigen::MatrixXd phi = test_support::matrix(ref["inputs"]["Phi_a"]);
  const Eigen::MatrixXd gamma = test_support::matrix(ref["inputs"]["Gamma_a"]);
  const Eigen::MatrixXd q = test_support::matrix(ref["inputs"]["Q"]);
  const Eigen::MatrixXd r = test_support::matrix(ref["inputs"]["R"]);
  const Eigen::MatrixXd k_ref = test_support::matrix(ref["expected"]["K_full"]);
  const Eigen::MatrixXd p_ref = test_support::matrix(ref["expected"]["P"]);
  // Scaling as the design uses it: currents 2 A, positions 25 µm, velocities 25 µm·ω₀, integrals 25 µm.
  Eigen::VectorXd dx(16);
  dx << Eigen::VectorXd::Constant(4, 2.0), Eigen::VectorXd::Constant(4, 25e-6),
      Eigen::VectorXd::Constant(4, 25e-6 * 240.0), Eigen::VectorXd::Constant(4, 25e-6);
  const auto solution = rt::design::solve_dare(phi, gamma, q, r, dx, Eigen::VectorXd::Constant(4, 2.0));
  EXPECT_LT((solution.k - k_ref).norm() / k_ref.norm(), 1e-6) << solution.k.row(0);
  EXPECT_LT((solution.p - p_ref).norm() / p_ref.norm(), 1e-6);
  // Closed-loop poles agree with Octave's.
  const Eigen::VectorXd re = test_support::vector(ref["expected"]["closed_loop_poles_re"]);
  const Eigen::VectorXd im = test_support::vector(ref["expected"]["closed_loop_poles_im"]);
  for (Eigen::Index i = 0; i < re.size(); ++i) {
    const std::complex<double> expected(re(i), im(i));
    double best = 1.0;
    for (Eigen::Index j = 0; j < solution.closed_loop_poles.size(); ++j) {
      best = std::min(best, std::abs(solution.closed_loop_poles(j) - expected));
    }
    EXPECT_LT(best, 1e-7) << expected;
  }
  // Invariants, independently of the solver: the DARE residual of P and the optimality identity.
  EXPECT_LT(rt::design::dare_relative_residual(phi, gamma, q, r, solution.p), 1e-9);
  const Eigen::MatrixXd k_identity =
      (r + gamma.transpose() * solution.p * gamma).lu().solve(gamma.transpose() * solution.p * phi);
  EXPECT_LT((k_identity - solution.k).norm() / solution.k.norm(), 1e-8);
  EXPECT_LT(solution.relative_residual, 1e-10);
  EXPECT_LT(solution.spectral_radius, 1.0);
  // The Octave P satisfies our residual as well (the residual function is not tuned to our P).
  EXPECT_LT(rt::design::dare_relative_residual(phi, gamma, q, r, p_ref), 1e-6);
}

TEST(Dare, UnscaledSolveStillChecksOut) {
  // Without scaling the problem is badly scaled (Q ≈ 4e9 vs R = 0.25); the solution must still
  // pass the residual and stability checks or be rejected, never returned silently wrong.
  const auto ref = test_support::reference_case("lqr_bryson_table1");
  const Eigen::MatrixXd phi = test_support::matrix(ref["inputs"]["Phi_a"]);
  const Eigen::MatrixXd gamma = test_support::matrix(ref["inputs"]["Gamma_a"]);
  const Eigen::MatrixXd q = test_support::matrix(ref["inputs"]["Q"]);
  const Eigen::MatrixXd r = test_support::matrix(ref["inputs"]["R"]);
  try {
    const auto solution = rt::design::solve_dare(phi, gamma, q, r);
    EXPECT_LT(solution.relative_residual, 1e-8);
    EXPECT_LT(solution.spectral_radius, 1.0);
  } catch (const rt::design::DesignError& error) {
    EXPECT_TRUE(error.code() == DesignErrorCode::riccati_failed || error.code() == DesignErrorCode::unstable_result)
        << error.what();
  }
}

TEST(Dare, ErrorPaths) {
  const Eigen::MatrixXd phi = Eigen::MatrixXd::Identity(2, 2) * 1.1;
  Eigen::MatrixXd gamma(2, 1);
  gamma << 1, 0;  // the second unstable mode is not reachable
  const Eigen::MatrixXd q = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::MatrixXd r = scalar(1.0);
  auto expect_code = [](auto&& call, DesignErrorCode code, const std::string& field) {
    try {
      call();
      ADD_FAILURE() << "expected DesignError " << rt::design::to_string(code);
    } catch (const rt::design::DesignError& error) {
      EXPECT_EQ(error.code(), code) << error.what();
      EXPECT_EQ(error.field(), field) << error.what();
    }
  };
  expect_code([&] { (void)rt::design::solve_dare(phi, gamma, q, r); }, DesignErrorCode::not_stabilisable, "gamma");
  Eigen::MatrixXd q_blind = Eigen::MatrixXd::Zero(2, 2);
  q_blind(0, 0) = 1.0;
  expect_code([&] { (void)rt::design::solve_dare(phi, Eigen::MatrixXd::Identity(2, 2), q_blind, Eigen::MatrixXd::Identity(2, 2)); },
              DesignErrorCode::not_detectable, "q");
  expect_code([&] { (void)rt::design::solve_dare(phi, Eigen::MatrixXd::Ones(3, 1), q, r); },
              DesignErrorCode::dimension_mismatch, "gamma");
  expect_code([&] { (void)rt::design::solve_dare(phi, Eigen::MatrixXd::Identity(2, 2), q, r); },
              DesignErrorCode::dimension_mismatch, "r");
  Eigen::MatrixXd q_nan = q;
  q_nan(1, 1) = std::nan("");
  expect_code([&] { (void)rt::design::solve_dare(phi, Eigen::MatrixXd::Identity(2, 2), q_nan, Eigen::MatrixXd::Identity(2, 2)); },
              DesignErrorCode::non_finite, "q");
  expect_code([&] { (void)rt::design::solve_dare(phi, Eigen::MatrixXd::Identity(2, 2), -q, Eigen::MatrixXd::Identity(2, 2)); },
              DesignErrorCode::invalid_input, "q");
  expect_code([&] { (void)rt::design::solve_dare(phi, Eigen::MatrixXd::Identity(2, 2), q, Eigen::MatrixXd::Zero(2, 2)); },
              DesignErrorCode::invalid_input, "r");
  expect_code([&] { (void)rt::design::solve_dare(phi, Eigen::MatrixXd::Identity(2, 2), q, Eigen::MatrixXd::Identity(2, 2),
                                                 Eigen::VectorXd::Constant(2, -1.0)); },
              DesignErrorCode::invalid_input, "state_scale");
}

}  // namespace
