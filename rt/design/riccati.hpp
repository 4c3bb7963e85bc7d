#pragma once
/// @file
/// Discrete algebraic Riccati equation through SLICOT SB02OD (generalised Schur / QZ method on
/// the extended symplectic pencil). This is the only file that talks to SB02OD.
///
///   P = ΦᵀPΦ − ΦᵀPΓ (R + ΓᵀPΓ)⁻¹ ΓᵀPΦ + Q,   K = (R + ΓᵀPΓ)⁻¹ ΓᵀPΦ,   u = −K x
///
/// Scaling: with x = D_x x̃ and u = D_u ũ (diagonal, positive) the solver sees
/// Φ̃ = D_x⁻¹ Φ D_x, Γ̃ = D_x⁻¹ Γ D_u, Q̃ = D_x Q D_x, R̃ = D_u R D_u, and P = D_x⁻¹ P̃ D_x⁻¹,
/// K = D_u K̃ D_x⁻¹. Choosing D so that the weighted quantities are O(1) (e.g. positions in units
/// of m_n, currents in units of u_max) keeps Q ≈ 1.6e9 from ruining the pencil's conditioning.
/// Checks: relative residual ‖P − Ric(P)‖_F / ‖P‖_F (in the scaled coordinates) and the
/// closed-loop spectral radius ρ(Φ − ΓK) < 1; failures throw DesignError.

#include <Eigen/Core>

namespace rt::design {

struct DareSolution {
  Eigen::MatrixXd p;                        ///< stabilising solution (physical units)
  Eigen::MatrixXd k;                        ///< optimal gain, u = −K x
  Eigen::VectorXcd closed_loop_poles;       ///< eig(Φ − ΓK)
  double spectral_radius = 0.0;             ///< max |eig(Φ − ΓK)|
  double relative_residual = 0.0;           ///< scaled DARE residual, see above
  double reciprocal_condition = 0.0;        ///< SB02OD RCOND of the U₁₁ solve
};

/// Solves the DARE. `state_scale` / `input_scale` are the diagonals of D_x, D_u (empty = ones).
/// Throws DesignError (dimension_mismatch, non_finite, invalid_input for Q not symmetric PSD or
/// R not symmetric PD, riccati_failed, unstable_result).
DareSolution solve_dare(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma, const Eigen::MatrixXd& q,
                        const Eigen::MatrixXd& r, const Eigen::VectorXd& state_scale = {},
                        const Eigen::VectorXd& input_scale = {});

/// ‖P − (ΦᵀPΦ − ΦᵀPΓ(R+ΓᵀPΓ)⁻¹ΓᵀPΦ + Q)‖_F / max(‖P‖_F, ‖Q‖_F): an independent check usable on any
/// candidate P (tests use it on the Octave reference P too).
double dare_relative_residual(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma, const Eigen::MatrixXd& q,
                              const Eigen::MatrixXd& r, const Eigen::MatrixXd& p);

}  // namespace rt::design
