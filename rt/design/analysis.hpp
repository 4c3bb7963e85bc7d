#pragma once
/// @file
/// Closed-loop analysis of a radial design: the complete loop (plant Φ, estimator, integrators) and
/// its frequency responses.
///
/// Controller (y → u, r = 0), state ξ = [x̂; x_I]:
///   ξ(k+1) = A_c ξ + B_c y,  u = C_c ξ,
///   A_c = [Φ − ΓK − LC, −ΓK_I; 0, I],  B_c = [L; g I],  C_c = [−K, −K_I]
///   H(z) = −C_c (zI − A_c)⁻¹ B_c, so u = −H y
/// Plant P(z) = C (zI − Φ)⁻¹ Γ, z = e^{jωT_s}; continuous plant P(jω) = C (jωI − A)⁻¹ B.
/// Loop gain L_o = P H; output sensitivity S = (I + P H)⁻¹; complementary T = I − S;
/// input sensitivity S_i = (I + H P)⁻¹.
/// The full closed loop [x; x̂; x_I] has the eigenvalues eig(Φ_a − Γ_a K_a) ∪ eig(Φ − LC) (separation).
///
/// These are the one definition of the controller realisation and of the closed-loop matrix: the
/// design's analysis, the server's check of a stored gain set on another model and the retune's
/// predicted sensitivities all build them here.

#include <complex>
#include <vector>

#include <Eigen/Core>

#include "rt/control/gain_set.hpp"
#include "rt/design/radial_design.hpp"

namespace rt::design {

/// A radial controller as the loop runs it (rt/control/gain_set.hpp): its estimator's model
/// Φ_g (n×n), Γ_g (n×m), C_g (p×n), the gains K (m×n), K_I (m×p), L (n×p) and the integrator gain g.
struct ControllerMatrices {
  Eigen::MatrixXd phi, gamma, c, k, k_i, l;
  double integrator_gain_s = 1.0;
};
ControllerMatrices controller_matrices(const RadialDesign& design);
ControllerMatrices controller_matrices(const rt::control::RadialGainSet& gains);

/// A_c, B_c, C_c above (state ξ = [x̂; x_I], u = C_c ξ).
struct ControllerRealisation {
  Eigen::MatrixXd a, b, c;
};
ControllerRealisation controller_realisation(const ControllerMatrices& controller);

/// The complete discrete loop, state [x; x̂; x_I], of the plant (Φ, Γ, C) under `controller`, whose
/// estimator may use another model (Φ_g, Γ_g, C_g) than the plant:
///   x(k+1)   = Φ x − Γ K x̂ − Γ K_I x_I
///   x̂(k+1)  = L C x + (Φ_g − Γ_g K − L C_g) x̂ − Γ_g K_I x_I
///   x_I(k+1) = g C x + x_I
/// Throws DesignError (dimension_mismatch, field "controller") when the sizes do not fit.
Eigen::MatrixXd closed_loop_matrix(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma, const Eigen::MatrixXd& c,
                                   const ControllerMatrices& controller);

struct ClosedLoopAnalysis {
  Eigen::MatrixXd closed_loop_matrix;  ///< (2n+p) square, state [x; x̂; x_I]
  Eigen::VectorXcd poles;              ///< its eigenvalues
  double spectral_radius = 0.0;
  bool stable = false;
};

ClosedLoopAnalysis analyse_closed_loop(const RadialDesign& design);

struct FrequencyResponsePoint {
  double frequency_hz = 0.0;
  Eigen::MatrixXcd plant_discrete;     ///< P(e^{jωT_s}), 4 × 4 (m/A)
  Eigen::MatrixXcd plant_continuous;   ///< P(jω)
  Eigen::MatrixXcd controller;         ///< H(e^{jωT_s}) (A/m), u = −H y
  Eigen::MatrixXcd sensitivity;        ///< S
  Eigen::MatrixXcd complementary_sensitivity;  ///< T
  Eigen::MatrixXcd input_sensitivity;  ///< S_i
};

/// Frequencies must be finite and 0 < f < 1/(2T_s); throws DesignError naming "frequencies_hz".
std::vector<FrequencyResponsePoint> frequency_responses(const RadialDesign& design,
                                                        const std::vector<double>& frequencies_hz);

/// Peak of the largest singular value of S over the given points (ISO 14839-3 style figure).
double peak_sensitivity(const std::vector<FrequencyResponsePoint>& points);

}  // namespace rt::design
