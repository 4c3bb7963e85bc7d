#pragma once
/// @file
/// A Bus that simulates the *design* model, not the twin's truth: step IV's "simulated lift-up with
/// the design model". Radial: the full model (10) (current loop ω_bw/(s+ω_bw) per axis + rigid rotor
/// (6)-(7)) built by rt::model from machine.json; axial: the point mass (11). Added to the linear models:
///
/// - gravity: with F_q = [0, −m g, 0, 0] and F_q = T_bᵀ F_b, the bearing-plane acceleration is
///   q̈_b += T_b M⁻¹ F_q = [0, −g, 0, −g] (both bearing planes fall with g, independent of geometry);
/// - a hard backup-bearing stop at the bearing planes: after every sub-step, an end outside the
///   circle |(x_b, y_b)| ≤ C_min is projected back onto it and its outward velocity removed
///   (perfectly inelastic, frictionless); the axial point mass stops at ±axial clearance likewise;
/// - the drives' current limit (|i_ref| per end), CiA 402 enable handshake (currents flow only in
///   operation_enabled), and the process image in integer mA / nm like the real drives.
///
/// Integration: exact ZOH of [A | B G] over T_s / substeps, gravity as a constant input; the rotor
/// does not rotate (encoder 0), so the dq ↔ xy transform is at θ_e = offset.
/// The rotor starts resting on the backup bearings: y_b = −C_min at both ends.

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "rt/bus/bus.hpp"
#include "rt/loop/frame_transform.hpp"
#include "rt/model/machine_parameters.hpp"

namespace rt::bus {

struct DesignModelBusConfig {
  rt::model::MachineParameters machine{};
  rt::loop::LevitationFrame frame{};   ///< must match the loop's
  int substeps = 4;                    ///< integration sub-steps per cycle (stop resolution)
  bool start_on_backup_bearings = true;
};

class DesignModelBus final : public Bus {
 public:
  /// Builds and discretises the models; throws std::invalid_argument naming the bad field.
  explicit DesignModelBus(const DesignModelBusConfig& config);

  BusStatus exchange(const ProcessOutputs& outputs, ProcessInputs& inputs) override;
  void advance_virtual_time(double dt_s) override;
  int latency_cycles() const override { return 1; }

  /// Model states for tests: [i (4); q_b (4); q̇_b (4)] and [z; ż].
  const Eigen::Matrix<double, 12, 1>& radial_state() const { return x_; }
  const Eigen::Vector2d& axial_state() const { return z_; }
  /// Sensor positions y = C x, m.
  Eigen::Vector4d sensor_positions() const { return c_ * x_; }
  double time_s() const { return time_s_; }

 private:
  void step_drive_state(std::size_t drive, std::uint16_t controlword);
  void enforce_stops();

  DesignModelBusConfig config_;
  double sub_dt_s_ = 0.0;
  Eigen::Matrix<double, 12, 12> phi_;
  Eigen::Matrix<double, 12, 5> gamma_;   // [B  gravity]
  Eigen::Matrix<double, 4, 12> c_;
  Eigen::Matrix2d phi_z_;
  Eigen::Vector2d gamma_z_;
  Eigen::Matrix<double, 12, 1> x_ = Eigen::Matrix<double, 12, 1>::Zero();
  Eigen::Vector2d z_ = Eigen::Vector2d::Zero();
  Eigen::Vector4d i_ref_xy_ = Eigen::Vector4d::Zero();
  double i_ref_axial_ = 0.0;
  std::array<std::uint16_t, kDriveCount> status_{};
  double time_s_ = 0.0;
};

}  // namespace rt::bus
