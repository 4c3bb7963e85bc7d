#pragma once
/// @file
/// Radial model with the first bending mode and per-bearing K_x, K_i — the model the fit updates
/// and the retune designs on (the rigid model (10) of rt/model extended; off the cycle).
///
/// Generalised coordinates ξ = [q; η], q = [x, y, α_x, α_y] (rt/model T_b, T_s conventions),
/// η = [η_x, η_y] the mass-normalised modal coordinates of the first bending mode in the x–z and
/// y–z planes (unit √kg·m, shapes φ in 1/√kg, modal mass 1):
///
///   bearing displacement   q_b = T_b q + Φ_a η,   Φ_a = [φ_a,D 0; 0 φ_a,D; φ_a,ND 0; 0 φ_a,ND]
///   sensor output          y   = T_s q + Φ_c η    (Φ_c likewise with φ_c,D, φ_c,ND)
///   bearing force          F   = K_x q_b + K_i i,  K_x = diag(K_x,D, K_x,D, K_x,ND, K_x,ND), K_i alike
///   mechanics              M_g ξ̈ + D_g ξ̇ + K_g ξ = T_gᵀ F,   T_g = [T_b Φ_a],
///                          M_g = blkdiag(m, m, J_t, J_t, 1, 1), D_g = blkdiag(0₄, 2ζω_f I₂),
///                          K_g = blkdiag(0₄, ω_f² I₂)
///   actuator (8)           i̇ = ω_bw (i_ref − i)
///
/// State x = [i (4, A); ξ (6); ξ̇ (6)], 16 states; input i_ref (A), output y (m). Standstill (Ω = 0).
/// The discrete form adds the loop's `latency_cycles` as delay states w(k+1) = u(k) in front of the
/// ZOH plant, so it is the plant from the demand computed in cycle k to the position read in cycle
/// k, the same thing the identification measures: G(z) = C(zI − Φ)⁻¹Γ · z^{−L}.

#include <array>
#include <vector>

#include <Eigen/Core>

#include "rt/ident/frf.hpp"
#include "rt/model/machine_parameters.hpp"
#include "rt/model/state_space.hpp"

namespace rt::ident {

inline constexpr int kFlexibleStates = 16;

struct FlexibleModelParameters {
  rt::model::MachineParameters machine;               ///< mass, inertia, geometry, T_s (K_x, K_i below)
  std::array<double, 2> position_stiffness_n_per_m{672e3, 672e3};  ///< K_x per bearing [D, ND]
  std::array<double, 2> current_stiffness_n_per_a{29.0, 29.0};     ///< K_i per bearing [D, ND]
  double actuator_bandwidth_rad_s = 6283.185307179586;             ///< ω_bw
  double bending_frequency_hz = 600.0;                ///< ω_f/2π (free-free, without K_x)
  double bending_damping_ratio = 0.007;               ///< ζ
  std::array<double, 2> shape_bearing{-0.11, -0.11};  ///< φ_a [D, ND] (1/√kg)
  std::array<double, 2> shape_sensor{0.42, 0.42};     ///< φ_c [D, ND] (1/√kg)
  int latency_cycles = 1;                             ///< delay states of the discrete model
  /// Extra dead time of the drives (computation/PWM, s), e^{−jωτ} on the FRF. The state-space forms
  /// (build_flexible_*, hence the retune) leave it out; it is small against T_s (≈ 25 µs).
  double actuator_delay_s = 0.0;
};

/// Starting point from a machine description (Table 1 K_x, K_i on both ends) and a guessed mode.
FlexibleModelParameters flexible_parameters_from_machine(const rt::model::MachineParameters& machine,
                                                         int latency_cycles);

/// Continuous 16-state model. Throws std::invalid_argument naming the field on bad values.
rt::model::ContinuousStateSpace build_flexible_continuous(const FlexibleModelParameters& p);
/// ZOH at machine.sample_time_s plus 4·latency_cycles delay states (16 + 4L states).
rt::model::DiscreteStateSpace build_flexible_discrete(const FlexibleModelParameters& p);
/// G(e^{jωT_s}) including the latency and e^{−jω·actuator_delay_s}, at each frequency (Hz).
std::vector<Matrix4cd> flexible_frf(const FlexibleModelParameters& p, const std::vector<double>& frequencies_hz);

/// Model overlay: the design model (10) of rt/model (rigid rotor + actuator), ZOH, times z^{−L}.
std::vector<Matrix4cd> design_model_frf(const rt::model::MachineParameters& machine, int latency_cycles,
                                        const std::vector<double>& frequencies_hz);

/// C(zI − Φ)⁻¹Γ·z^{−L} for a discrete model (no delay states in it).
std::vector<Matrix4cd> discrete_frf(const rt::model::DiscreteStateSpace& d, int extra_delay_cycles,
                                    const std::vector<double>& frequencies_hz);

}  // namespace rt::ident
