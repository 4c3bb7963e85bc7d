// The single wrapper around SLICOT SB02OD (Fortran): argument marshalling, scaling and checks.
#include "rt/design/riccati.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "rt/design/design_error.hpp"

extern "C" void sb02od_(const char* dico, const char* jobb, const char* fact, const char* uplo, const char* jobl,
                        const char* sort, const int* n, const int* m, const int* p, const double* a, const int* lda,
                        const double* b, const int* ldb, const double* q, const int* ldq, const double* r,
                        const int* ldr, const double* l, const int* ldl, double* rcond, double* x, const int* ldx,
                        double* alfar, double* alfai, double* beta, double* s, const int* lds, double* t,
                        const int* ldt, double* u, const int* ldu, const double* tol, int* iwork, double* dwork,
                        const int* ldwork, int* bwork, int* info, std::size_t, std::size_t, std::size_t,
                        std::size_t, std::size_t, std::size_t);

namespace rt::design {
namespace {

void require_finite(const Eigen::MatrixXd& matrix, const char* field) {
  if (!matrix.allFinite()) throw DesignError(DesignErrorCode::non_finite, field, "contains NaN or Inf");
}

/// PBH test: every eigenvalue λ of Φ with |λ| ≥ 1 must keep [Φ − λI, Γ] (stabilisable) and
/// [Φ − λI; Q] (detectable) at full rank n.
void check_stabilisable_detectable(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma, const Eigen::MatrixXd& q) {
  const Eigen::Index n = phi.rows();
  const Eigen::VectorXcd eigenvalues = phi.eigenvalues();
  // Rank is invariant under scaling a block, so bring Γ and Q to the size of Φ first: otherwise a
  // Q of 1e9 next to Φ ≈ I would make every rank decision meaningless.
  const double scale = std::max(phi.norm(), 1.0);
  const Eigen::MatrixXd gamma_n = gamma * (scale / std::max(gamma.norm(), 1e-300));
  const Eigen::MatrixXd q_n = q * (scale / std::max(q.norm(), 1e-300));
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::complex<double> lambda = eigenvalues(i);
    if (std::abs(lambda) < 1.0 - 1e-9) continue;
    const Eigen::MatrixXcd shifted = phi.cast<std::complex<double>>() - lambda * Eigen::MatrixXcd::Identity(n, n);
    Eigen::MatrixXcd controllability(n, n + gamma.cols());
    controllability << shifted, gamma_n.cast<std::complex<double>>();
    Eigen::MatrixXcd observability(2 * n, n);
    observability << shifted, q_n.cast<std::complex<double>>();
    const double tolerance = 1e-11 * scale;
    const auto sigma_c = Eigen::JacobiSVD<Eigen::MatrixXcd>(controllability).singularValues();
    if (sigma_c(n - 1) < tolerance) {
      throw DesignError(DesignErrorCode::not_stabilisable, "gamma",
                        "the mode at z = " + std::to_string(lambda.real()) + (lambda.imag() >= 0 ? "+" : "") +
                            std::to_string(lambda.imag()) + "j (|z| >= 1) cannot be influenced by the inputs");
    }
    const auto sigma_o = Eigen::JacobiSVD<Eigen::MatrixXcd>(observability).singularValues();
    if (sigma_o(n - 1) < tolerance) {
      throw DesignError(DesignErrorCode::not_detectable, "q",
                        "the mode at z = " + std::to_string(lambda.real()) + (lambda.imag() >= 0 ? "+" : "") +
                            std::to_string(lambda.imag()) + "j (|z| >= 1) carries no weight in Q");
    }
  }
}

}  // namespace

double dare_relative_residual(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma, const Eigen::MatrixXd& q,
                              const Eigen::MatrixXd& r, const Eigen::MatrixXd& p) {
  const Eigen::MatrixXd pg = p * gamma;
  const Eigen::MatrixXd gain_core = (r + gamma.transpose() * pg).ldlt().solve(pg.transpose() * phi);
  const Eigen::MatrixXd riccati = phi.transpose() * p * phi - phi.transpose() * pg * gain_core + q;
  return (p - riccati).norm() / std::max({p.norm(), q.norm(), 1e-300});
}

DareSolution solve_dare(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma, const Eigen::MatrixXd& q,
                        const Eigen::MatrixXd& r, const Eigen::VectorXd& state_scale,
                        const Eigen::VectorXd& input_scale) {
  const Eigen::Index n = phi.rows();
  const Eigen::Index m = gamma.cols();
  if (n == 0 || phi.cols() != n) throw DesignError(DesignErrorCode::dimension_mismatch, "phi", "must be square, non-empty");
  if (gamma.rows() != n || m == 0) {
    throw DesignError(DesignErrorCode::dimension_mismatch, "gamma", "must have " + std::to_string(n) + " rows");
  }
  if (q.rows() != n || q.cols() != n) {
    throw DesignError(DesignErrorCode::dimension_mismatch, "q", "must be " + std::to_string(n) + " x " + std::to_string(n));
  }
  if (r.rows() != m || r.cols() != m) {
    throw DesignError(DesignErrorCode::dimension_mismatch, "r", "must be " + std::to_string(m) + " x " + std::to_string(m));
  }
  require_finite(phi, "phi");
  require_finite(gamma, "gamma");
  require_finite(q, "q");
  require_finite(r, "r");
  Eigen::VectorXd dx = state_scale.size() == 0 ? Eigen::VectorXd::Ones(n) : state_scale;
  Eigen::VectorXd du = input_scale.size() == 0 ? Eigen::VectorXd::Ones(m) : input_scale;
  if (dx.size() != n || !dx.allFinite() || (dx.array() <= 0.0).any()) {
    throw DesignError(DesignErrorCode::invalid_input, "state_scale", "must hold " + std::to_string(n) + " finite values > 0");
  }
  if (du.size() != m || !du.allFinite() || (du.array() <= 0.0).any()) {
    throw DesignError(DesignErrorCode::invalid_input, "input_scale", "must hold " + std::to_string(m) + " finite values > 0");
  }

  // Scaled problem (see header).
  const Eigen::MatrixXd phi_s = dx.cwiseInverse().asDiagonal() * phi * dx.asDiagonal();
  const Eigen::MatrixXd gamma_s = dx.cwiseInverse().asDiagonal() * gamma * du.asDiagonal();
  Eigen::MatrixXd q_s = dx.asDiagonal() * q * dx.asDiagonal();
  Eigen::MatrixXd r_s = du.asDiagonal() * r * du.asDiagonal();
  if ((q_s - q_s.transpose()).norm() > 1e-12 * std::max(q_s.norm(), 1e-300)) {
    throw DesignError(DesignErrorCode::invalid_input, "q", "must be symmetric");
  }
  if ((r_s - r_s.transpose()).norm() > 1e-12 * std::max(r_s.norm(), 1e-300)) {
    throw DesignError(DesignErrorCode::invalid_input, "r", "must be symmetric");
  }
  q_s = 0.5 * (q_s + q_s.transpose()).eval();
  r_s = 0.5 * (r_s + r_s.transpose()).eval();
  const Eigen::VectorXd q_eigen = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(q_s).eigenvalues();
  if (q_eigen.minCoeff() < -1e-10 * std::max(q_eigen.cwiseAbs().maxCoeff(), 1e-300)) {
    throw DesignError(DesignErrorCode::invalid_input, "q", "must be positive semidefinite (smallest eigenvalue " +
                                                               std::to_string(q_eigen.minCoeff()) + ")");
  }
  const Eigen::VectorXd r_eigen = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(r_s).eigenvalues();
  if (r_eigen.minCoeff() <= 1e-12 * r_eigen.cwiseAbs().maxCoeff()) {
    throw DesignError(DesignErrorCode::invalid_input, "r", "must be positive definite (smallest eigenvalue " +
                                                               std::to_string(r_eigen.minCoeff()) + ")");
  }
  check_stabilisable_detectable(phi_s, gamma_s, q_s);

  const int ni = static_cast<int>(n);
  const int mi = static_cast<int>(m);
  const int p_unused = 1;
  const int ld_pencil = 2 * ni + mi;
  const int ld_u = 2 * ni;
  const int ld_l = 1;
  const double l_zero = 0.0;
  double rcond = 0.0;
  Eigen::MatrixXd x(n, n);
  std::vector<double> alfar(2 * n), alfai(2 * n), beta(2 * n);
  std::vector<double> s(static_cast<std::size_t>(ld_pencil) * ld_pencil);
  std::vector<double> t(static_cast<std::size_t>(ld_pencil) * 2 * ni);
  std::vector<double> u(static_cast<std::size_t>(ld_u) * ld_u);
  const double tolerance = 0.0;  // SLICOT default (machine precision based)
  std::vector<int> iwork(std::max({1, mi, 2 * ni}));
  const int ldwork = std::max({7 * (2 * ni + 1) + 16, 16 * ni, 2 * ni + mi, 3 * mi}) * 4;
  std::vector<double> dwork(ldwork);
  std::vector<int> bwork(2 * n);
  int info = 0;
  Eigen::MatrixXd a_copy = phi_s, b_copy = gamma_s, q_copy = q_s, r_copy = r_s;  // SB02OD may overwrite
  sb02od_("D", "B", "N", "U", "Z", "S", &ni, &mi, &p_unused, a_copy.data(), &ni, b_copy.data(), &ni, q_copy.data(),
          &ni, r_copy.data(), &mi, &l_zero, &ld_l, &rcond, x.data(), &ni, alfar.data(), alfai.data(), beta.data(),
          s.data(), &ld_pencil, t.data(), &ld_pencil, u.data(), &ld_u, &tolerance, iwork.data(), dwork.data(), &ldwork,
          bwork.data(), &info, 1, 1, 1, 1, 1, 1);
  if (info != 0) {
    static const char* const reasons[] = {"",
                                          "the extended matrix pencil is singular",
                                          "the QZ algorithm failed",
                                          "reordering of the generalised eigenvalues failed",
                                          "reordering changed the eigenvalues (ill-conditioned problem)",
                                          "the stable deflating subspace does not have dimension n",
                                          "the system for the solution is singular (no stabilising solution)"};
    const std::string reason = info > 0 && info <= 6 ? reasons[info] : "illegal argument " + std::to_string(-info);
    throw DesignError(DesignErrorCode::riccati_failed, "dare", "SB02OD info " + std::to_string(info) + ": " + reason);
  }
  x = 0.5 * (x + x.transpose()).eval();
  if (!x.allFinite()) throw DesignError(DesignErrorCode::riccati_failed, "dare", "SB02OD returned a non-finite solution");

  const Eigen::MatrixXd xg = x * gamma_s;
  const Eigen::MatrixXd k_s = (r_s + gamma_s.transpose() * xg).ldlt().solve(xg.transpose() * phi_s);

  DareSolution solution;
  solution.reciprocal_condition = rcond;
  solution.relative_residual = dare_relative_residual(phi_s, gamma_s, q_s, r_s, x);
  solution.p = dx.cwiseInverse().asDiagonal() * x * dx.cwiseInverse().asDiagonal();
  solution.k = du.asDiagonal() * k_s * dx.cwiseInverse().asDiagonal();
  solution.closed_loop_poles = (phi_s - gamma_s * k_s).eigenvalues();
  solution.spectral_radius = solution.closed_loop_poles.cwiseAbs().maxCoeff();
  if (!(solution.relative_residual < 1e-8)) {
    throw DesignError(DesignErrorCode::riccati_failed, "dare",
                      "relative residual " + std::to_string(solution.relative_residual) + " too large");
  }
  if (!(solution.spectral_radius < 1.0)) {
    throw DesignError(DesignErrorCode::unstable_result, "dare",
                      "closed-loop spectral radius " + std::to_string(solution.spectral_radius) + " >= 1");
  }
  return solution;
}

}  // namespace rt::design
