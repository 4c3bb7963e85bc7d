#pragma once
/// @file
/// Radial mechanics of the twin: 4-DOF rigid rotor with gyroscopics plus the first bending mode in
/// both planes, with the bearings' negative position stiffness, as one linear system discretised
/// exactly (matrix exponential, forces held over the step).
///
/// Coordinates p = [x, y, α_x, α_y, η_x, η_y] (m, m, rad, rad, √kg·m), state s = [p; ṗ].
/// Displacement at an axial position z with mode-shape value φ = φ(z) (paper eq. 4 generalised):
///   x(z) = x + z·α_y + φ·η_x,   y(z) = y + z·α_x + φ·η_y       (W(z) = ∂[x(z), y(z)]/∂p)
/// so with z = −a at the D bearing this is T_b's rows x_D = x − a·α_y, y_D = y − a·α_x.
/// A point force F = [F_x, F_y] at z enters as the generalised force Q = W(z)ᵀ·F.
/// Equations (spin Ω about +z, x → y counter-clockwise seen from +z):
///   m ẍ = Q_x,  m ÿ = Q_y,
///   J_t α̈_x = +J_p Ω α̇_y + Q_αx,   J_t α̈_y = −J_p Ω α̇_x + Q_αy,
///   η̈ + 2ζω_f η̇ + ω_f² η = Q_η            (per plane, modal mass 1)
/// with the bearings' magnetic stiffness Σ_j K_x,j·W(z_j)ᵀW(z_j) on the right-hand side (it pushes
/// away from the centre). Forward whirl (nutation at J_pΩ/J_t) then turns x → y for Ω > 0.
/// α_x is the slope dy/dz and α_y the slope dx/dz (the paper's T_b), so α_x = −θ_x, α_y = θ_y for
/// the right-handed rotations θ about x and y; the gyroscopic signs above follow from dH/dt = M.

#include <Eigen/Core>

#include "rt/twin/rig_sim_parameters.hpp"

namespace rt::twin {

class RotorMechanics {
 public:
  static constexpr int kCoordinates = 6;
  static constexpr int kStates = 12;
  using State = Eigen::Matrix<double, kStates, 1>;
  using Coordinates = Eigen::Matrix<double, kCoordinates, 1>;
  using PointMap = Eigen::Matrix<double, 2, kCoordinates>;
  using SystemMatrix = Eigen::Matrix<double, kStates, kStates>;
  using InputMatrix = Eigen::Matrix<double, kStates, kCoordinates>;

  RotorMechanics() = default;
  /// `step_s`: the normal step (one current sample); `contact_step_s`: micro-step in contact.
  RotorMechanics(const RigSimParameters& parameters, double step_s, double contact_step_s);

  /// W(z) for a point at z with mode-shape value φ.
  static PointMap point_map(double z_m, double mode_shape);

  /// Continuous-time ṡ = A(Ω)·s + B·Q.
  SystemMatrix continuous_system(double omega_rad_s) const;
  InputMatrix continuous_input() const;

  /// Refreshes the discretisation when |Ω − Ω_cached| exceeds the configured tolerance.
  void prepare(double omega_rad_s);
  /// s ← Φ·s + Γ·Q over one normal step. Coefficient-based (lazy) products: for 12 × 12 fixed
  /// sizes Eigen's default product dispatches to its general GEMV kernel, whose set-up cost
  /// dominated the twin step (callgrind: 35 % of the instructions of a contact step).
  void advance(State& s, const Coordinates& q) const { s = step(phi_, gamma_, s, q); }
  /// s ← Φ_c·s + Γ_c·Q over one contact micro-step (refreshes the contact matrices lazily).
  void advance_contact(State& s, const Coordinates& q, double omega_rad_s);
  /// The two halves of advance_contact, for a predictor-corrector that reuses Φ_c·s:
  /// contact_free_response = Φ_c·s (refreshing Φ_c, Γ_c as advance_contact does), then
  /// add_contact_input(Φ_c·s, Q) = Φ_c·s + Γ_c·Q — bit-identical to advance_contact.
  State contact_free_response(const State& s, double omega_rad_s);
  State add_contact_input(const State& free_response, const Coordinates& q) const {
    State next = free_response;
    next.noalias() += gamma_contact_.lazyProduct(q);
    return next;
  }
  /// The same two halves over one normal step (Φ·s, then Φ·s + Γ·Q): a resting contact's
  /// predictor-corrector over the whole sample.
  State free_response(const State& s) const { return phi_.lazyProduct(s); }
  State add_input(const State& free_response, const Coordinates& q) const {
    State next = free_response;
    next.noalias() += gamma_.lazyProduct(q);
    return next;
  }

  static State step(const SystemMatrix& phi, const InputMatrix& gamma, const State& s, const Coordinates& q) {
    State next = phi.lazyProduct(s);
    next.noalias() += gamma.lazyProduct(q);
    return next;
  }

  const PointMap& bearing_d() const { return bearing_d_; }
  const PointMap& bearing_nd() const { return bearing_nd_; }
  const PointMap& sensor_d() const { return sensor_d_; }
  const PointMap& sensor_nd() const { return sensor_nd_; }
  const PointMap& backup_d() const { return backup_d_; }
  const PointMap& backup_nd() const { return backup_nd_; }
  /// Number of times the matrices were recomputed (benchmarks and tests).
  long refresh_count() const { return refresh_count_; }

 private:
  void discretise(double omega, double step_s, SystemMatrix& phi, InputMatrix& gamma) const;

  RigSimParameters parameters_{};
  double step_s_ = 0.0;
  double contact_step_s_ = 0.0;
  PointMap bearing_d_ = PointMap::Zero(), bearing_nd_ = PointMap::Zero();
  PointMap sensor_d_ = PointMap::Zero(), sensor_nd_ = PointMap::Zero();
  PointMap backup_d_ = PointMap::Zero(), backup_nd_ = PointMap::Zero();
  double omega_cached_ = 0.0;
  double omega_contact_cached_ = 0.0;
  bool contact_valid_ = false;
  SystemMatrix phi_ = SystemMatrix::Identity();
  InputMatrix gamma_ = InputMatrix::Zero();
  SystemMatrix phi_contact_ = SystemMatrix::Identity();
  InputMatrix gamma_contact_ = InputMatrix::Zero();
  long refresh_count_ = 0;
};

}  // namespace rt::twin
