#pragma once
/// @file
/// MIMO state-feedback pole placement, u = −K x, eig(Φ − Γ K) = requested set.
///
/// Methods:
///  - schur (SLICOT SB01BD, Varga's Schur method): any self-conjugate set, including poles of any
///    multiplicity (the paper's initial choice: all 16 poles at z = exp(−√(K_x/m)·T_s)). Not
///    optimised for robustness.
///  - robust (Kautsky–Nichols–Van Dooren "method 0"): chooses the closed-loop eigenvectors X
///    column by column, each in its admissible subspace S_j = ker(U₁ᵀ(Φ − λ_j I)), as orthogonal
///    as possible to the others, which minimises the eigenvalue sensitivity κ(X). Applies when every
///    pole's multiplicity is ≤ rank Γ; complex pairs are handled with conjugate eigenvector pairs.
///  - automatic: robust where it applies, else schur.
/// Conditioning: κ₂(X) of the unit-column eigenvector matrix of Φ − ΓK (1 = perfectly robust;
/// for a defective repeated pole it is very large or infinite — the numbers say so honestly).

#include <complex>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace rt::design {

enum class PlacementMethod { automatic, schur, robust };

const char* to_string(PlacementMethod method);

struct PolePlacementResult {
  Eigen::MatrixXd k;                    ///< u = −K x
  Eigen::VectorXcd achieved_poles;      ///< eig(Φ − ΓK), matched to the requested order
  PlacementMethod method_used = PlacementMethod::schur;
  double eigenvector_condition = 0.0;   ///< κ₂(X) as above
  double max_pole_error = 0.0;          ///< max |achieved − requested| after matching
  int stability_warnings = 0;           ///< SB01BD IWARN (schur only)
  int robust_iterations = 0;            ///< KNV sweeps (robust only)
};

/// Throws DesignError: dimension_mismatch, non_finite, invalid_input (set not closed under
/// conjugation, field `poles`), placement_failed (multiplicity > rank Γ for robust; SB01BD info),
/// uncontrollable (a mode cannot be moved).
PolePlacementResult place_poles(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma,
                                const std::vector<std::complex<double>>& poles,
                                PlacementMethod method = PlacementMethod::automatic);

/// Greedy nearest matching of `achieved` to `requested` (both size n): returns achieved reordered.
Eigen::VectorXcd match_poles(const Eigen::VectorXcd& achieved, const std::vector<std::complex<double>>& requested);

}  // namespace rt::design
