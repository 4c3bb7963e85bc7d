#include "rt/control/supervisor.hpp"
#include "rt/control/planar_magnitude.hpp"

#include <cmath>

namespace rt::control {

void Supervisor::reset_counters() {
  consecutive_bus_errors_ = 0;
  overrun_bucket_ = 0;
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

  if (!in.all_finite) return TripCause::non_finite;
  // Like overruns, bus errors trip only while currents flow: a landed rotor has nothing to drop, and
  // a segment still coming up (or recovering to OP) must not leave the rig tripped before a lift-up.
  if (controlling && consecutive_bus_errors_ >= config_.bus_errors_to_trip) return TripCause::bus_fault;
  for (std::size_t d = 0; d < bus::kDriveCount; ++d) {
    if (!in.drive_enabled[d]) continue;
    const bool fault_bit = (in.statusword[d] & bus::statusword::mask_short) == bus::statusword::fault;
    if (fault_bit || in.error_code[d] != 0) return TripCause::drive_fault;
  }
  if (in.sensor_status != 0) return TripCause::sensor_fault;
  for (double i : in.current_magnitude_a)
    if (i > config_.overcurrent_a) return TripCause::overcurrent;
  if (overrun_bucket_ > static_cast<std::int64_t>(config_.max_overruns) * window) return TripCause::overruns;
  if (controlling && in.missed_deadlines >= static_cast<std::uint32_t>(config_.max_missed_deadlines_in_a_row))
    return TripCause::overruns;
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
