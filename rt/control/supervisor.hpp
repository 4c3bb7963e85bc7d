#pragma once
/// @file
/// The supervisor: per-cycle safety checks that trip the rig (currents off, rotor onto the backup
/// bearings). Checked in this order, the first failing check is the recorded cause:
///   1. non-finite measurement / estimate / output          → non_finite
///   2. while currents flow: `bus_errors_to_trip` consecutive bus errors → bus_fault
///   3. a drive in `drive_enabled` in fault (statusword or error code) → drive_fault
///   4. sensor terminal status ≠ 0                            → sensor_fault
///   5. |i| (dq magnitude) of a drive that carries the rotor (axial, levitation) > overcurrent_a
///                                                            → overcurrent
///   6. while the controllers run: a drive that carries the rotor out of "operation enabled"
///      (no fault: a slave out of OP, a lost enable) for `drive_dropout_cycles_to_trip` cycles in a
///      row → drive_lost. Shorter dropouts are ridden through: the loop re-enables the drive.
///   For drive_fault, overcurrent and drive_lost, `tripping_drive()` names the drive. The torque drives never
///   trip here: the loop stops the torque and keeps the rotor up (its per-drive policy).
///   7. while currents flow (lifting, levitated, landing): overrun budget exceeded (leaky bucket:
///      more than `max_overruns` within about `overrun_window_cycles` cycles), or one stall of
///      `max_missed_deadlines_in_a_row` missed deadlines      → overruns. A landed rotor carries no
///      current, so late cycles there are counted (RigRuntime's counters) but cannot trip.
///   8. while levitated: an end's radial displacement |(x, y)| at its sensor > position_trip_fraction · clearance_m,
///      or |z| > position_trip_fraction · axial_clearance_m  → position_limit
///   9. |speed| > max_speed_rad_s                             → speed_limit

#include <array>
#include <cstdint>

#include "rt/bus/bus.hpp"
#include "rt/control/rig_state.hpp"

namespace rt::control {

struct SupervisorConfig {
  double clearance_m = 250e-6;            ///< radial backup-bearing clearance seen at the sensors, m
  double axial_clearance_m = 250e-6;      ///< axial backup clearance, m
  double position_trip_fraction = 0.8;    ///< trip beyond this fraction of clearance while levitated
  double overcurrent_a = 12.0;            ///< measured-current trip threshold (per drive, dq magnitude), A
  int bus_errors_to_trip = 40;            ///< consecutive bad exchanges before a bus_fault trip
  int drive_dropout_cycles_to_trip = 20;  ///< cycles a rotor-carrying drive may be out of operation enabled
  /// Overruns tolerated within the window while currents flow. One missed deadline delays one
  /// control update by 50 µs, which a loop with a few-hundred-Hz crossover tolerates; what endangers
  /// the rotor is a sustained loss of real time, so the default budget (10 % of cycles) trips on
  /// that and not on the wake-up jitter of a non-RT kernel or a VM (measured on the 2-vCPU
  /// development VM: about 1.5 % of cycles late on average, in bursts). Tighten it on a PREEMPT_RT host.
  int max_overruns = 2000;
  int overrun_window_cycles = 20000;      ///< window of the overrun budget (1 s at 20 kHz)
  /// Deadlines missed in one go (a stall) that trip at once while currents flow: 100 = 5 ms without
  /// a control update, in which the unstable rigid-body modes (≈ 2.9 ms time constant) grow a
  /// deviation about 5.5-fold. The development VM shows single stalls of up to ≈ 4 ms.
  int max_missed_deadlines_in_a_row = 100;
  double max_speed_rad_s = 3300.0;        ///< overspeed trip, rad/s
};

/// Everything the supervisor looks at in one cycle (filled by the loop, SI units).
struct SupervisorInputs {
  RigState state = RigState::landed;
  bus::BusStatus bus_status = bus::BusStatus::ok;
  std::array<double, 4> position_m{};
  double axial_position_m = 0.0;
  std::array<double, bus::kDriveCount> current_magnitude_a{};
  std::array<bool, bus::kDriveCount> drive_enabled{};  ///< drives whose fault trips (energised, carrying the rotor)
  std::array<bool, bus::kDriveCount> drive_operational{};  ///< statusword says "operation enabled"
  bool controllers_running = false;                     ///< the controllers drive the currents
  std::array<std::uint16_t, bus::kDriveCount> statusword{};
  std::array<std::uint16_t, bus::kDriveCount> error_code{};
  std::uint16_t sensor_status = 0;
  bool overrun = false;
  std::uint32_t missed_deadlines = 0;     ///< deadlines skipped before this cycle (0 when on time)
  /// False where the plant waits for the loop (rt::bus::PlantTime::per_exchange): overruns are
  /// then counted but cannot trip (the loop's OverrunPolicy).
  bool overruns_can_trip = true;
  bool all_finite = true;
  double speed_rad_s = 0.0;
};

class Supervisor {
 public:
  explicit Supervisor(const SupervisorConfig& config = {}) : config_(config) {}
  /// Returns the trip cause (none if all checks pass). Updates the bus-error and overrun counters.
  TripCause check(const SupervisorInputs& in);
  void reset_counters();
  /// The drive of the last drive_fault or overcurrent verdict (rt::bus::kNoDrive otherwise).
  std::uint8_t tripping_drive() const { return tripping_drive_; }
  const SupervisorConfig& config() const { return config_; }
  void set_config(const SupervisorConfig& config) { config_ = config; }

 private:
  SupervisorConfig config_;
  int consecutive_bus_errors_ = 0;
  std::int64_t overrun_bucket_ = 0;
  std::uint8_t tripping_drive_ = bus::kNoDrive;
  std::array<int, bus::kDriveCount> dropout_cycles_{};
};

}  // namespace rt::control
