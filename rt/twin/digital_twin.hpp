#pragma once
/// @file
/// The digital twin of the rig: what the SimBus (and the EtherCAT virtual slaves) put behind the
/// process image. It sees only DriveOutputs (controlwords, dq current references in mA) and
/// produces DriveInputs (CiA 402 statuswords, measured dq currents) and SensorInputs (positions in
/// nm, encoder counts).
///
/// ## Force convention (the loop implements the exact inverse)
/// Rotor angle θ_m (rad, +z right-handed, x → y), encoder counts = round(θ_m·65536/2π) mod 65536
/// (encoder zero = rotor d axis along +x). Electrical angle θ_e = p·θ_m, p = MotorParameters::pole_pairs.
/// Each levitation drive's dq current (d = current_a, q = current_b) produces at its bearing
///     F_x + j·F_y = K_i·(i_d + j·i_q)·e^{+jθ_e}·κ  +  K_x·(x_b + j·y_b)
/// with κ = 1 + κ_c·L_t·(i_td + j·i_tq)/ψ_pm the torque-winding coupling of the same motor
/// (κ = 1 without torque current). At θ = 0: i_d → +F_x, i_q → +F_y. The loop's inverse is
///     i_d + j·i_q = (F_x,ref + j·F_y,ref)/K_i · e^{−jθ_e}.
/// Both drives' dq frames rotate with θ_e (winding model (9) uses ω = p·Ω).
/// Torque drives: T = 1.5·p·ψ_pm·i_q (N·m about +z); the axial drive uses current_a only:
/// m z̈ = K_x,ax·z + K_i,ax·i_ax.
///
/// ## Time
/// One `step()` = one bus cycle (SimulationParameters::cycle_time_s, 50 µs), made of current
/// samples of the drives (25 µs); each sample advances the mechanics exactly with the forces held
/// (e^{A h}); near or in contact the sample is split into `contact_substeps` micro-steps with the
/// contact force recomputed each micro-step. Sensor and current inputs are latched at the end of
/// each step (noise drawn then), so `inputs()` is a pure read.
///
/// Real-time safe: fixed-size Eigen, no allocation, no lock, nothing throws in `step()`.

#include <array>
#include <complex>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "rt/bus/process_image.hpp"
#include "rt/twin/backup_bearing.hpp"
#include "rt/twin/drive_model.hpp"
#include "rt/twin/noise_source.hpp"
#include "rt/twin/rig_sim_parameters.hpp"
#include "rt/twin/rotor_mechanics.hpp"

namespace rt::twin {

/// The twin's true state (for tests and diagnostics only; the loop never sees it).
struct TwinTrueState {
  Eigen::Vector4d q = Eigen::Vector4d::Zero();        ///< [x, y, α_x, α_y] at the CoM (m, rad)
  Eigen::Vector4d q_dot = Eigen::Vector4d::Zero();    ///< time derivative
  Eigen::Vector2d bending = Eigen::Vector2d::Zero();  ///< [η_x, η_y] modal coordinates (√kg·m)
  Eigen::Vector2d bending_dot = Eigen::Vector2d::Zero();
  double axial_position_m = 0.0;
  double axial_velocity_m_s = 0.0;
  double angle_rad = 0.0;                             ///< θ_m in [0, 2π)
  double speed_rad_s = 0.0;                           ///< Ω
  std::array<double, bus::kDriveCount> current_a_a{}; ///< true winding currents (d / axial)
  std::array<double, bus::kDriveCount> current_b_a{}; ///< true winding currents (q)
};

/// Forces of the last current sample (tests: weight on contacts, force convention).
struct TwinForces {
  Eigen::Vector2d bearing_d_n = Eigen::Vector2d::Zero();   ///< magnetic force at the D bearing (incl. K_x·q_b)
  Eigen::Vector2d bearing_nd_n = Eigen::Vector2d::Zero();
  Eigen::Vector2d backup_d_n = Eigen::Vector2d::Zero();    ///< contact force on the rotor, D backup bearing
  Eigen::Vector2d backup_nd_n = Eigen::Vector2d::Zero();
  double axial_stop_n = 0.0;
  double motor_torque_nm = 0.0;
  bool in_contact = false;                                 ///< any radial contact during the last step
};

/// The twin's own discrete linearisation at standstill (θ = 0, Ω = 0, at the centre, drives enabled,
/// no gravity/noise): x⁺ = Φx + Γu, y = Cx over one cycle, u = [i_d D, i_q D, i_d ND, i_q ND] references
/// (A; ≡ [i_x D, i_y D, i_x ND, i_y ND] at θ = 0) held over the cycle, y = the four radial sensor
/// positions [x_D, y_D, x_ND, y_ND] (m) at the end of the cycle. Includes the current loops with
/// their delay, and the bending mode. Through SimBus (latency L cycles) the measured FRF is
/// H(z)·z^{−(L−1)}.
struct LinearisedPlant {
  Eigen::MatrixXd phi;
  Eigen::MatrixXd gamma;
  Eigen::MatrixXd c;
  double sample_time_s = 0.0;
};

class DigitalTwin {
 public:
  /// Throws std::invalid_argument naming the first inconsistent field (never on the cyclic path).
  explicit DigitalTwin(const RigSimParameters& parameters);

  /// Latches controlwords and current references of all five drives (applied from the next step).
  void apply_outputs(const bus::ProcessOutputs& outputs);
  /// Advances one cycle.
  void step();
  /// Inputs latched at the end of the last step (or at construction).
  const bus::ProcessInputs& inputs() const { return inputs_; }

  // --- fault injection -------------------------------------------------------------------------
  void inject_drive_fault(bus::DriveIndex drive, std::uint16_t error_code);
  /// The drive's current control runs away (DriveModel::inject_current_runaway): an overcurrent.
  void inject_overcurrent(bus::DriveIndex drive) { drives_[index(drive)].inject_current_runaway(); }
  /// Marks sensor channels invalid (bit n = PositionChannel n) in SensorInputs::status.
  void set_sensor_invalid_mask(std::uint16_t mask) { sensor_invalid_mask_ = mask; }

  // --- test accessors --------------------------------------------------------------------------
  const RigSimParameters& true_parameters() const { return parameters_; }
  TwinTrueState true_state() const;
  /// Overwrites the mechanical state and the winding currents (drives keep their CiA 402 state).
  void set_true_state(const TwinTrueState& state);
  /// Holds the radial rotor fixed (a test fixture, as in the paper's force measurement): the
  /// forces are still computed, the radial mechanics do not move.
  void set_rotor_clamped(bool clamped) { clamped_ = clamped; }
  const TwinForces& forces() const { return forces_; }
  double time_s() const { return time_s_; }
  std::uint64_t cycle_count() const { return cycles_; }
  Cia402State drive_state(bus::DriveIndex drive) const { return drives_[index(drive)].state(); }
  /// Continuous radial system at speed Ω (for gyroscopic checks): ṡ = A(Ω)s + BQ.
  RotorMechanics::SystemMatrix radial_system_matrix(double omega_rad_s) const {
    return mechanics_.continuous_system(omega_rad_s);
  }
  long matrix_refresh_count() const { return mechanics_.refresh_count(); }

  /// See LinearisedPlant. Allocates: never call on the cyclic path.
  LinearisedPlant linearised_plant() const;
  /// H(e^{jωT}) = C(e^{jωT}I − Φ)⁻¹Γ at each frequency (Hz); rows: sensors, columns: references.
  std::vector<Eigen::Matrix4cd> linearised_plant_frf(const std::vector<double>& frequencies_hz) const;
  /// The axial channel's G_z(e^{jωT}) = Z/I_z,ref (m/A) at each frequency (Hz): the rotor's axial
  /// point mass with its negative stiffness, driven through the axial drive's current loop, delay
  /// and limits-free winding, read off the twin's one-cycle map as linearised_plant() does.
  /// Allocates: never call on the cyclic path.
  std::vector<std::complex<double>> linearised_axial_frf(const std::vector<double>& frequencies_hz) const;

 private:
  static std::size_t index(bus::DriveIndex d) { return static_cast<std::size_t>(d); }
  /// A twin with this one's truth at the centre, standstill, drives enabled, no gravity, unbalance
  /// or contact: its one-cycle map is exactly linear in the states the linearisations perturb.
  DigitalTwin linearisation_base() const;
  void current_sample();
  bool contact_resting() const;
  bool contact_possible() const;
  std::complex<double> rotation_at(double theta);
  bool axial_contact_possible() const;
  void latch_inputs();
  void pack_linear_state(Eigen::VectorXd& x) const;
  void unpack_linear_state(const Eigen::VectorXd& x);
  int linear_state_size() const;

  RigSimParameters parameters_;
  double sample_time_s_ = 0.0;
  int samples_per_cycle_ = 1;
  double contact_step_s_ = 0.0;
  RotorMechanics mechanics_;
  RotorMechanics::State radial_ = RotorMechanics::State::Zero();
  RotorMechanics::Coordinates gravity_force_ = RotorMechanics::Coordinates::Zero();
  double axial_z_ = 0.0;
  double axial_zdot_ = 0.0;
  Eigen::Matrix2d axial_phi_ = Eigen::Matrix2d::Identity();
  Eigen::Vector2d axial_gamma_ = Eigen::Vector2d::Zero();
  Eigen::Matrix2d axial_phi_contact_ = Eigen::Matrix2d::Identity();
  Eigen::Vector2d axial_gamma_contact_ = Eigen::Vector2d::Zero();
  double theta_ = 0.0;
  double omega_ = 0.0;
  double rotation_theta_ = 0.0;                    // cache of e^{jθ}
  std::complex<double> rotation_{1.0, 0.0};
  std::array<DriveModel, bus::kDriveCount> drives_{};
  std::complex<double> unbalance_phase_d_{1.0, 0.0};
  std::complex<double> unbalance_phase_nd_{1.0, 0.0};
  std::array<std::complex<double>, 4> runout_{};  // 1× D, 1× ND, 2× D, 2× ND phasors (m)
  NoiseSource noise_;
  bus::ProcessInputs inputs_{};
  TwinForces forces_{};
  std::uint16_t sensor_invalid_mask_ = 0;
  bool clamped_ = false;
  double time_s_ = 0.0;
  std::uint64_t cycles_ = 0;
};

/// Checks the parameters the physics needs (positive masses, steps dividing the cycle, …).
/// Returns nullptr when usable, else the dotted name of the first bad field (rig-sim.json key).
const char* first_invalid_rig_sim_field(const RigSimParameters& parameters);

}  // namespace rt::twin
