#pragma once
/// @file
/// States of the rig sequencer and the causes of a supervisor trip.

#include <cstdint>

namespace rt::control {

/// landed → lifting → levitating → (identifying | rotating) → landing → landed; tripped from anywhere.
enum class RigState : std::uint8_t {
  landed = 0,       ///< currents off, rotor resting on the backup bearings
  lifting = 1,      ///< controller on, reference moving the rotor from the backup bearings to centre
  levitating = 2,   ///< held at the reference, ready for identification or rotation
  identifying = 3,  ///< levitating with an excitation running
  rotating = 4,     ///< levitating with the D-end torque drive speed loop active
  landing = 5,      ///< reference lowered to the resting position, then currents off
  tripped = 6,      ///< supervisor (or operator) cut the currents; the rotor fell onto the backup bearings
};
const char* to_string(RigState state);

/// True in the states where the rotor is meant to float (position limits apply).
constexpr bool is_levitated(RigState s) {
  return s == RigState::levitating || s == RigState::identifying || s == RigState::rotating;
}
/// True in the states where the radial and axial controllers drive currents.
constexpr bool currents_enabled(RigState s) {
  return s == RigState::lifting || is_levitated(s) || s == RigState::landing;
}

/// Why the supervisor tripped.
enum class TripCause : std::uint8_t {
  none = 0,
  position_limit = 1,   ///< a sensor position beyond the configured fraction of clearance while levitated
  overcurrent = 2,      ///< a measured current beyond the overcurrent threshold
  overruns = 3,         ///< too many cycle overruns in the sliding window
  bus_fault = 4,        ///< consecutive bus exchanges not ok
  drive_fault = 5,      ///< a drive reported a fault (statusword fault bit or error code)
  sensor_fault = 6,     ///< the sensor terminal flagged a channel invalid
  non_finite = 7,       ///< NaN/Inf in a measurement, estimate or output
  lift_timeout = 8,     ///< the lift-up did not reach the reference band in time
  commanded = 9,        ///< operator trip command
  speed_limit = 10,     ///< measured speed above the configured maximum
  drive_lost = 11,      ///< a drive carrying the rotor left "operation enabled" without a fault for too long
};
const char* to_string(TripCause cause);

}  // namespace rt::control
