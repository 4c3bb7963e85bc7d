#pragma once
/// @file
/// Messages between the rest of the program and the loop thread. All travel through bounded
/// lock-free SPSC rings (rt/telemetry/spsc_ring.hpp) and are applied at a cycle boundary.

#include <cstdint>

#include "rt/bus/process_image.hpp"
#include "rt/control/gain_set.hpp"
#include "rt/control/rig_state.hpp"
#include "rt/control/sequencer.hpp"

namespace rt::loop {

enum class CommandType : std::uint8_t {
  lift = 0,            ///< landed → lifting (profile, ramp_time_s); with `with_gains`, on that gain set
  land = 1,            ///< lifting | levitating → landing
  trip = 2,            ///< anything → tripped (commanded)
  rotate = 3,          ///< levitating | rotating → rotating at speed_rad_s
  stop_rotation = 4,   ///< rotating: speed to 0, then levitating
  identify_begin = 5,  ///< levitating → identifying (the excitation hook runs)
  identify_end = 6,    ///< identifying → levitating
  reset = 7,           ///< tripped → landed, and a fault reset of every drive in fault (also
                       ///< accepted without a trip while a drive is in fault: landed, or a torque drive)
  load_gains = 8,      ///< new radial (+ axial) gain set; bumpless when levitated, else loaded fresh
};
const char* to_string(CommandType type);

struct Command {
  CommandType type = CommandType::trip;
  std::uint64_t sequence = 0;                 ///< filled by the sender; echoed in the result
  /// The sender may withdraw it until the loop claims it (RigRuntime::send): the loop applies it
  /// only if it wins the claim, so a command is either answered or never applied.
  bool withdrawable = false;
  control::LiftProfile profile = control::LiftProfile::step;
  double ramp_time_s = 0.0;
  double speed_rad_s = 0.0;
  std::uint32_t gain_set_id = 0;              ///< id of the gain set (db), reported in the snapshot
  bool has_axial = false;                     ///< load_gains: also replace the axial PID gains
  /// lift: load `radial` (+ axial if has_axial) and `gain_set_id` first, only if the lift itself
  /// would be accepted, so a refused lift leaves the loaded gains as they were.
  bool with_gains = false;
  control::RadialGainSet radial{};
  control::AxialPidGains axial{};
};

struct CommandResult {
  std::uint64_t sequence = 0;
  bool accepted = false;
  const char* reason = nullptr;  ///< static string when refused
  std::uint64_t cycle = 0;       ///< cycle at which it was applied or refused
};

enum class EventKind : std::uint8_t {
  state_changed = 0,
  trip = 1,
  touchdown = 2,
  gains_switched = 3,
  capture_frozen = 4,
  drive_fault = 5,   ///< a drive entered its fault state (drive, error_code), whatever the reaction
  torque_off = 6,    ///< the torque stopped while rotating (cause drive_fault or overcurrent, drive): coasting
};
const char* to_string(EventKind kind);

struct Event {
  EventKind kind = EventKind::state_changed;
  std::uint64_t cycle = 0;
  double time_s = 0.0;
  control::RigState state = control::RigState::landed;   ///< state after the event
  control::RigState previous = control::RigState::landed;
  control::TripCause cause = control::TripCause::none;    ///< for trip and torque_off
  std::uint32_t gain_set_id = 0;                          ///< for gains_switched
  std::uint8_t drive = bus::kNoDrive;                     ///< rt::bus::DriveIndex for drive_fault, torque_off and
                                                          ///< trips caused by a drive (drive_fault, overcurrent)
  std::uint16_t error_code = 0;                           ///< the drive's error code (0x603F) for drive_fault
};

}  // namespace rt::loop
