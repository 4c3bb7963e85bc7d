// DARE checked against published benchmark problems whose exact stabilising solution is given in
// closed form by the source (not derived from this code's output).
//
// Source: P. Benner, A. J. Laub, V. Mehrmann, "A Collection of Benchmark Examples for the Numerical
// Solution of Algebraic Riccati Equations II: Discrete-Time Case", Tech. Report SPC 95_23,
// Fak. f. Mathematik, TU Chemnitz-Zwickau, Dec. 1995 (the DAREX collection; the example numbers
// below are the DAREX example indices of that report). Equation solved there:
//   0 = AᵀXA − X − (AᵀXB)(R + BᵀXB)⁻¹(BᵀXA) + Q   (S = 0 in all cases used here),
// i.e. the project's P = ΦᵀPΦ − ΦᵀPΓ(R + ΓᵀPΓ)⁻¹ΓᵀPΦ + Q with Φ = A, Γ = B, P = X.
// The gain is checked against K = (R + BᵀXB)⁻¹BᵀXA evaluated on the published X.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "rt/design/riccati.hpp"

namespace {

Eigen::MatrixXd published_gain(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const Eigen::MatrixXd& r,
                               const Eigen::MatrixXd& x) {
  const Eigen::MatrixXd lhs = r + b.transpose() * x * b;
  return lhs.partialPivLu().solve(b.transpose() * x * a);
}

void expect_matches(const rt::design::DareSolution& solution, const Eigen::MatrixXd& x_expected,
                    const Eigen::MatrixXd& k_expected, double rel_tol) {
  ASSERT_EQ(solution.p.rows(), x_expected.rows());
  ASSERT_EQ(solution.p.cols(), x_expected.cols());
  ASSERT_EQ(solution.k.rows(), k_expected.rows());
  ASSERT_EQ(solution.k.cols(), k_expected.cols());
  EXPECT_LE((solution.p - x_expected).norm(), rel_tol * x_expected.norm())
      << "P =\n" << solution.p << "\nexpected\n" << x_expected;
  EXPECT_LE((solution.k - k_expected).norm(), rel_tol * std::max(1.0, k_expected.norm()))
      << "K =\n" << solution.k << "\nexpected\n" << k_expected;
  EXPECT_LT(solution.spectral_radius, 1.0);
}

// DAREX Example 1: A = [4 3; −4.5 −3.5], B = [1; −1], R = 1, Q = [9 6; 6 4] (rank one, A has the
// eigenvalue 1 on the unit circle). Published solution X = (1 + √5)/2 · [9 6; 6 4].
TEST(DarePublished, BenchmarkExample1GoldenRatio) {
  Eigen::MatrixXd a(2, 2), b(2, 1), q(2, 2);
  a << 4.0, 3.0, -4.5, -3.5;
  b << 1.0, -1.0;
  q << 9.0, 6.0, 6.0, 4.0;
  const Eigen::MatrixXd r = Eigen::MatrixXd::Identity(1, 1);
  const Eigen::MatrixXd x = (1.0 + std::sqrt(5.0)) / 2.0 * q;
  const auto solution = rt::design::solve_dare(a, b, q, r);
  expect_matches(solution, x, published_gain(a, b, r, x), 1e-9);
}

// DAREX Example 5: A = [0 1; 0 0], B = [0; 1], R = 1, Q = [1 2; 2 4] (singular Q).
// Published solution X = [1 2; 2 2 + √5].
TEST(DarePublished, BenchmarkExample5) {
  Eigen::MatrixXd a(2, 2), b(2, 1), q(2, 2), x(2, 2);
  a << 0.0, 1.0, 0.0, 0.0;
  b << 0.0, 1.0;
  q << 1.0, 2.0, 2.0, 4.0;
  x << 1.0, 2.0, 2.0, 2.0 + std::sqrt(5.0);
  const Eigen::MatrixXd r = Eigen::MatrixXd::Identity(1, 1);
  const auto solution = rt::design::solve_dare(a, b, q, r);
  // Closed form of the gain for this case: K = [0, 2/(3 + √5)] (BᵀXA picks X(1, 0) = 2).
  Eigen::MatrixXd k(1, 2);
  k << 0.0, 2.0 / (3.0 + std::sqrt(5.0));
  ASSERT_LE((published_gain(a, b, r, x) - k).norm(), 1e-14);
  expect_matches(solution, x, k, 1e-10);
}

// DAREX Example 13 (parameter d): U = I − (2/3)·ones(3), A = U diag(0, 1, 3) U, B = I, R = Q = d·I.
// Published solution X = d · U diag(1, (1 + √5)/2, (9 + √85)/2) U. Run for a few values of d (the
// report's default is 10⁶); K is independent of d.
TEST(DarePublished, BenchmarkExample13Parametric) {
  const Eigen::MatrixXd u = Eigen::MatrixXd::Identity(3, 3) - (2.0 / 3.0) * Eigen::MatrixXd::Ones(3, 3);
  const Eigen::MatrixXd a = u * Eigen::Vector3d(0.0, 1.0, 3.0).asDiagonal() * u;
  const Eigen::MatrixXd b = Eigen::MatrixXd::Identity(3, 3);
  const Eigen::Vector3d x_eig(1.0, (1.0 + std::sqrt(5.0)) / 2.0, (9.0 + std::sqrt(85.0)) / 2.0);
  for (const double d : {1.0, 1e2, 1e6}) {
    SCOPED_TRACE(d);
    const Eigen::MatrixXd q = d * Eigen::MatrixXd::Identity(3, 3);
    const Eigen::MatrixXd r = d * Eigen::MatrixXd::Identity(3, 3);
    const Eigen::MatrixXd x = d * u * x_eig.asDiagonal() * u;
    const auto solution = rt::design::solve_dare(a, b, q, r);
    expect_matches(solution, x, published_gain(a, b, r, x), 1e-9);
  }
}

}  // namespace
