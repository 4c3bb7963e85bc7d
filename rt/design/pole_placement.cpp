// MIMO pole placement: SLICOT SB01BD (Varga's Schur method) and a KNV "method 0" robust variant.
#include "rt/design/pole_placement.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>

#include "rt/design/design_error.hpp"

extern "C" void sb01bd_(const char* dico, const int* n, const int* m, const int* np, const double* alpha, double* a,
                        const int* lda, const double* b, const int* ldb, double* wr, double* wi, int* nfp, int* nap,
                        int* nup, double* f, const int* ldf, double* z, const int* ldz, const double* tol,
                        double* dwork, const int* ldwork, int* iwarn, int* info, std::size_t);

namespace rt::design {
namespace {

using Complex = std::complex<double>;

std::string pole_text(Complex pole) {
  std::ostringstream out;
  out.precision(10);
  out << pole.real() << (pole.imag() >= 0 ? "+" : "") << pole.imag() << "j";
  return out.str();
}

/// Relative tolerance under which two poles count as the same (multiplicity, conjugate pairing).
constexpr double kSamePoleTolerance = 1e-9;

bool same_pole(Complex a, Complex b) { return std::abs(a - b) <= kSamePoleTolerance * std::max(1.0, std::abs(a)); }

/// Validates the set and returns it ordered so that each complex pair is (λ, λ̄) with Im λ > 0,
/// consecutively; real poles get an exactly zero imaginary part.
std::vector<Complex> ordered_self_conjugate(const std::vector<Complex>& poles) {
  std::vector<Complex> ordered;
  std::vector<bool> used(poles.size(), false);
  for (std::size_t i = 0; i < poles.size(); ++i) {
    if (!std::isfinite(poles[i].real()) || !std::isfinite(poles[i].imag())) {
      throw DesignError(DesignErrorCode::non_finite, "poles[" + std::to_string(i) + "]", "must be finite");
    }
  }
  for (std::size_t i = 0; i < poles.size(); ++i) {
    if (used[i]) continue;
    used[i] = true;
    const Complex pole = poles[i];
    if (std::abs(pole.imag()) <= kSamePoleTolerance * std::max(1.0, std::abs(pole))) {
      ordered.emplace_back(pole.real(), 0.0);
      continue;
    }
    std::size_t partner = poles.size();
    for (std::size_t j = i + 1; j < poles.size(); ++j) {
      if (!used[j] && same_pole(poles[j], std::conj(pole))) {
        partner = j;
        break;
      }
    }
    if (partner == poles.size()) {
      throw DesignError(DesignErrorCode::invalid_input, "poles[" + std::to_string(i) + "]",
                        "= " + pole_text(pole) + " has no complex-conjugate partner in the set");
    }
    used[partner] = true;
    const Complex upper(pole.real(), std::abs(pole.imag()));
    ordered.push_back(upper);
    ordered.push_back(std::conj(upper));
  }
  return ordered;
}

double eigenvector_condition(const Eigen::MatrixXd& closed_loop) {
  Eigen::EigenSolver<Eigen::MatrixXd> solver(closed_loop, true);
  if (solver.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  Eigen::MatrixXcd vectors = solver.eigenvectors();
  for (Eigen::Index j = 0; j < vectors.cols(); ++j) vectors.col(j).normalize();
  const auto sigma = Eigen::JacobiSVD<Eigen::MatrixXcd>(vectors).singularValues();
  const double smallest = sigma(sigma.size() - 1);
  return smallest > 0.0 ? sigma(0) / smallest : std::numeric_limits<double>::infinity();
}

int max_multiplicity(const std::vector<Complex>& poles) {
  int worst = 0;
  for (const Complex a : poles) {
    int count = 0;
    for (const Complex b : poles) count += same_pole(a, b) ? 1 : 0;
    worst = std::max(worst, count);
  }
  return worst;
}

int numerical_rank(const Eigen::MatrixXd& matrix) {
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(matrix);
  qr.setThreshold(1e-12);
  return static_cast<int>(qr.rank());
}

Eigen::MatrixXd place_schur(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma, const std::vector<Complex>& poles,
                            int& warnings) {
  const int n = static_cast<int>(phi.rows());
  const int m = static_cast<int>(gamma.cols());
  const int np = static_cast<int>(poles.size());
  const double alpha = 0.0;  // discrete: eigenvalues with |λ| < 0 are kept, i.e. every one is assigned
  Eigen::MatrixXd a = phi;
  Eigen::MatrixXd b = gamma;
  std::vector<double> wr(np), wi(np);
  for (int i = 0; i < np; ++i) {
    wr[i] = poles[i].real();
    wi[i] = poles[i].imag();
  }
  int nfp = 0, nap = 0, nup = 0, iwarn = 0, info = 0;
  Eigen::MatrixXd f = Eigen::MatrixXd::Zero(m, n);
  Eigen::MatrixXd z(n, n);
  const double tolerance = 0.0;  // SLICOT default
  const int ldwork = std::max({1, 5 * m, 5 * n, 2 * n + 4 * m}) * 4;
  std::vector<double> dwork(ldwork);
  sb01bd_("D", &n, &m, &np, &alpha, a.data(), &n, b.data(), &n, wr.data(), wi.data(), &nfp, &nap, &nup, f.data(), &m,
          z.data(), &n, &tolerance, dwork.data(), &ldwork, &iwarn, &info, 1);
  if (info == 3) {
    throw DesignError(DesignErrorCode::uncontrollable, "gamma",
                      "SB01BD: " + std::to_string(nup) + " uncontrollable mode(s): the pole set cannot be assigned");
  }
  if (info != 0) {
    static const char* const reasons[] = {"", "the Schur form of Phi could not be computed",
                                          "the requested set is not self-conjugate or has too few poles",
                                          "uncontrollable modes", "a 2x2 block could not be reduced"};
    const std::string reason = info > 0 && info <= 4 ? reasons[info] : "illegal argument " + std::to_string(-info);
    throw DesignError(DesignErrorCode::placement_failed, "poles", "SB01BD info " + std::to_string(info) + ": " + reason);
  }
  if (nup > 0) {
    throw DesignError(DesignErrorCode::uncontrollable, "gamma",
                      std::to_string(nup) + " uncontrollable mode(s) could not be moved");
  }
  if (nap + nfp != n) {
    throw DesignError(DesignErrorCode::placement_failed, "poles",
                      "SB01BD assigned " + std::to_string(nap) + " of " + std::to_string(n) + " poles");
  }
  warnings = iwarn;
  return -f;  // SB01BD gives A + B F; our convention is u = −K x
}

/// Kautsky–Nichols–Van Dooren method 0 with conjugate eigenvector pairs.
Eigen::MatrixXd place_robust(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma,
                             const std::vector<Complex>& poles, int& iterations) {
  const Eigen::Index n = phi.rows();
  const Eigen::Index m = gamma.cols();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr_gamma(gamma);
  const Eigen::MatrixXd q_full = qr_gamma.householderQ() * Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd u0 = q_full.leftCols(m);
  const Eigen::MatrixXd u1 = q_full.rightCols(n - m);
  const Eigen::MatrixXd z = qr_gamma.matrixQR().topRows(m).triangularView<Eigen::Upper>();

  // Admissible eigenvector subspaces S_j = ker(U1ᵀ(Φ − λ_j I)), orthonormal bases (n × m).
  std::vector<Eigen::MatrixXcd> subspaces(n);
  const Eigen::MatrixXcd phi_c = phi.cast<Complex>();
  const Eigen::MatrixXcd u1_c = u1.cast<Complex>();
  for (Eigen::Index j = 0; j < n; ++j) {
    if (m == n) {
      subspaces[j] = Eigen::MatrixXcd::Identity(n, n);
      continue;
    }
    const Eigen::MatrixXcd constraint = u1_c.adjoint() * (phi_c - poles[j] * Eigen::MatrixXcd::Identity(n, n));
    Eigen::HouseholderQR<Eigen::MatrixXcd> qr(constraint.adjoint());
    const Eigen::MatrixXcd q = qr.householderQ() * Eigen::MatrixXcd::Identity(n, n);
    subspaces[j] = q.rightCols(m);
  }
  // Initial eigenvectors: distinct basis columns for repeated poles.
  Eigen::MatrixXcd x(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    Eigen::Index occurrence = 0;
    for (Eigen::Index i = 0; i < j; ++i) occurrence += same_pole(poles[i], poles[j]) ? 1 : 0;
    x.col(j) = subspaces[j].col(occurrence % m);
  }
  auto is_upper_of_pair = [&](Eigen::Index j) { return poles[j].imag() > 0.0; };
  auto is_lower_of_pair = [&](Eigen::Index j) { return poles[j].imag() < 0.0; };
  for (Eigen::Index j = 0; j < n; ++j) {
    if (is_lower_of_pair(j)) x.col(j) = x.col(j - 1).conjugate();
  }

  double previous_volume = 0.0;
  iterations = 0;
  // |det X| rises monotonically; stop when a sweep gains less than 1e-5 relative (scipy's place_poles
  // uses 1e-3 and 30 sweeps), at most 60 sweeps.
  for (int sweep = 0; sweep < 60; ++sweep) {
    iterations = sweep + 1;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (is_lower_of_pair(j)) continue;
      Eigen::MatrixXcd others(n, n - 1);
      for (Eigen::Index i = 0, c = 0; i < n; ++i) {
        if (i != j) others.col(c++) = x.col(i);
      }
      Eigen::HouseholderQR<Eigen::MatrixXcd> qr(others);
      Eigen::VectorXcd y = (qr.householderQ() * Eigen::MatrixXcd::Identity(n, n)).col(n - 1);
      if (!is_upper_of_pair(j)) {  // real pole: the complement is conjugate-closed, make y real
        Eigen::Index k = 0;
        y.cwiseAbs().maxCoeff(&k);
        y = (y * (std::conj(y(k)) / std::abs(y(k)))).real().cast<Complex>();
      }
      Eigen::VectorXcd candidate = subspaces[j] * (subspaces[j].adjoint() * y);
      if (!is_upper_of_pair(j)) candidate = candidate.real().cast<Complex>();
      const double norm = candidate.norm();
      if (norm > 1e-12) x.col(j) = candidate / norm;
      if (is_upper_of_pair(j)) x.col(j + 1) = x.col(j).conjugate();
    }
    const double volume = std::abs(Eigen::PartialPivLU<Eigen::MatrixXcd>(x).determinant());
    if (sweep > 0 && std::abs(volume - previous_volume) <= 1e-5 * std::max(volume, 1e-300)) break;
    previous_volume = volume;
  }
  Eigen::VectorXcd lambda(n);
  for (Eigen::Index j = 0; j < n; ++j) lambda(j) = poles[j];
  Eigen::PartialPivLU<Eigen::MatrixXcd> lu(x);
  const Eigen::MatrixXcd target = x * lambda.asDiagonal() * lu.inverse();
  // Φ − ΓK = target  ⇒  K = Z⁻¹ U0ᵀ (Φ − target)
  const Eigen::MatrixXd target_real = target.real();
  return z.triangularView<Eigen::Upper>().solve(u0.transpose() * (phi - target_real));
}

}  // namespace

const char* to_string(PlacementMethod method) {
  switch (method) {
    case PlacementMethod::automatic: return "automatic";
    case PlacementMethod::schur: return "schur_sb01bd";
    case PlacementMethod::robust: return "robust_knv";
  }
  return "unknown";
}

Eigen::VectorXcd match_poles(const Eigen::VectorXcd& achieved, const std::vector<Complex>& requested) {
  const Eigen::Index n = achieved.size();
  Eigen::VectorXcd matched(n);
  std::vector<bool> used(n, false);
  for (Eigen::Index i = 0; i < n && i < static_cast<Eigen::Index>(requested.size()); ++i) {
    Eigen::Index best = -1;
    double best_distance = std::numeric_limits<double>::infinity();
    for (Eigen::Index j = 0; j < n; ++j) {
      const double distance = std::abs(achieved(j) - requested[i]);
      if (!used[j] && distance < best_distance) {
        best = j;
        best_distance = distance;
      }
    }
    if (best < 0) {  // non-finite eigenvalues: take the first unused one, the error check will fail
      best = static_cast<Eigen::Index>(std::find(used.begin(), used.end(), false) - used.begin());
    }
    used[best] = true;
    matched(i) = achieved(best);
  }
  return matched;
}

PolePlacementResult place_poles(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma,
                                const std::vector<Complex>& requested, PlacementMethod method) {
  const Eigen::Index n = phi.rows();
  if (n == 0 || phi.cols() != n) throw DesignError(DesignErrorCode::dimension_mismatch, "phi", "must be square, non-empty");
  if (gamma.rows() != n || gamma.cols() == 0) {
    throw DesignError(DesignErrorCode::dimension_mismatch, "gamma", "must have " + std::to_string(n) + " rows");
  }
  if (static_cast<Eigen::Index>(requested.size()) != n) {
    throw DesignError(DesignErrorCode::invalid_input, "poles",
                      "needs exactly " + std::to_string(n) + " poles, got " + std::to_string(requested.size()));
  }
  if (!phi.allFinite()) throw DesignError(DesignErrorCode::non_finite, "phi", "contains NaN or Inf");
  if (!gamma.allFinite()) throw DesignError(DesignErrorCode::non_finite, "gamma", "contains NaN or Inf");
  const std::vector<Complex> poles = ordered_self_conjugate(requested);

  const int rank = numerical_rank(gamma);
  const bool robust_applies = rank == gamma.cols() && max_multiplicity(poles) <= rank;
  PolePlacementResult result;
  if (method == PlacementMethod::robust && !robust_applies) {
    throw DesignError(DesignErrorCode::placement_failed, "poles",
                      "the robust (KNV) method needs every pole's multiplicity <= rank(gamma) = " +
                          std::to_string(rank) + " (largest multiplicity " + std::to_string(max_multiplicity(poles)) +
                          "); use the schur method (SB01BD) for repeated poles");
  }
  const auto finish = [&](Eigen::MatrixXd k, PlacementMethod used) {
    result.k = std::move(k);
    result.method_used = used;
    if (!result.k.allFinite()) {
      result.achieved_poles = Eigen::VectorXcd::Constant(n, std::numeric_limits<double>::quiet_NaN());
      result.eigenvector_condition = std::numeric_limits<double>::infinity();
      result.max_pole_error = std::numeric_limits<double>::infinity();
      return;
    }
    const Eigen::MatrixXd closed_loop = phi - gamma * result.k;
    result.achieved_poles = match_poles(closed_loop.eigenvalues(), poles);
    result.max_pole_error = result.k.allFinite() ? 0.0 : std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < n && result.k.allFinite(); ++i) {
      result.max_pole_error = std::max(result.max_pole_error, std::abs(result.achieved_poles(i) - poles[i]));
    }
    result.eigenvector_condition = eigenvector_condition(closed_loop);
  };
  if (method == PlacementMethod::robust || (method == PlacementMethod::automatic && robust_applies)) {
    finish(place_robust(phi, gamma, poles, result.robust_iterations), PlacementMethod::robust);
    // KNV places exactly when X stays well conditioned; if not, let the Schur method do it.
    if (result.k.allFinite() && result.max_pole_error <= 1e-6 * std::max(1.0, phi.norm())) return result;
    if (method == PlacementMethod::robust) {
      throw DesignError(DesignErrorCode::placement_failed, "poles",
                        "robust (KNV) placement missed a pole by " + std::to_string(result.max_pole_error) +
                            " (uncontrollable or nearly so)");
    }
  }
  int warnings = 0;
  finish(place_schur(phi, gamma, poles, warnings), PlacementMethod::schur);
  result.stability_warnings = warnings;
  result.robust_iterations = 0;
  if (!result.k.allFinite()) throw DesignError(DesignErrorCode::placement_failed, "poles", "gain is not finite");
  return result;
}

}  // namespace rt::design
