#include "rt/control/supervisor.hpp"
#include "rt/control/planar_magnitude.hpp"

#include <cmath>

namespace rt::control {

void Supervisor::reset_counters() {
  consecutive_bus_errors_ = 0;
  overrun_bucket_ = 0;
  dropout_cycles_.fill(0);
}

TripCause Supervisor::check(const SupervisorInputs& in) {
  // Leaky bucket: each overrun adds one window; every cycle drains max_overruns units, so the bucket
  // exceeds max_overruns·window only if more than max_overruns overruns fall within ≈ one window.
  const std::int64_t window = config_.overrun_window_cycles;
  const bool controlling = currents_enabled(in.state);
  if (in.overrun && controlling) overrun_bucket_ += window;
  overrun_bucket_ -= config_.max_overruns;
  if (overrun_bucket_ < 0) overrun_bucket_ = 0;
  consecutive_bus_errors_ = in.bus_status == bus::BusStatus::ok ? 0 : consecutive_bus_errors_ + 1;

  tripping_drive_ = bus::kNoDrive;
  if (!in.all_finite) return TripCause::non_finite;
  // Like overruns, bus errors trip only while currents flow: a landed rotor has nothing to drop, and
  // a segment still coming up (or recovering to OP) must not leave the rig tripped before a lift-up.
  if (controlling && consecutive_bus_errors_ >= config_.bus_errors_to_trip) return TripCause::bus_fault;
  for (std::size_t d = 0; d < bus::kDriveCount; ++d) {
    if (!in.drive_enabled[d] || !bus::drive_in_fault(in.statusword[d], in.error_code[d])) continue;
    tripping_drive_ = static_cast<std::uint8_t>(d);
    return TripCause::drive_fault;
  }
  if (in.sensor_status != 0) return TripCause::sensor_fault;
  for (std::size_t d = 0; d < bus::kDriveCount; ++d) {
    if (!bus::carries_rotor(static_cast<bus::DriveIndex>(d)) || !(in.current_magnitude_a[d] > config_.overcurrent_a))
      continue;
    tripping_drive_ = static_cast<std::uint8_t>(d);
    return TripCause::overcurrent;
  }
  for (std::size_t d = 0; d < bus::kDriveCount; ++d) {
    const bool dropped = in.controllers_running && bus::carries_rotor(static_cast<bus::DriveIndex>(d)) &&
                         !in.drive_operational[d];
    dropout_cycles_[d] = dropped ? dropout_cycles_[d] + 1 : 0;
    if (dropout_cycles_[d] >= config_.drive_dropout_cycles_to_trip) {
      tripping_drive_ = static_cast<std::uint8_t>(d);
      return TripCause::drive_lost;
    }
  }
  if (in.overruns_can_trip) {
    if (overrun_bucket_ > static_cast<std::int64_t>(config_.max_overruns) * window) return TripCause::overruns;
    if (controlling && in.missed_deadlines >= static_cast<std::uint32_t>(config_.max_missed_deadlines_in_a_row))
      return TripCause::overruns;
  }
  if (is_levitated(in.state)) {
    const double limit = config_.position_trip_fraction * config_.clearance_m;
    // the backup clearance is a circle: compare each end's radial displacement |(x, y)|
    for (int end = 0; end < 2; ++end)
      if (planar_magnitude(in.position_m[2 * end], in.position_m[2 * end + 1]) > limit) return TripCause::position_limit;
    if (std::abs(in.axial_position_m) > config_.position_trip_fraction * config_.axial_clearance_m)
      return TripCause::position_limit;
  }
  if (std::abs(in.speed_rad_s) > config_.max_speed_rad_s) return TripCause::speed_limit;
  return TripCause::none;
}

}  // namespace rt::control
