#include "rt/control/rig_state.hpp"

namespace rt::control {

const char* to_string(RigState state) {
  switch (state) {
    case RigState::landed: return "landed";
    case RigState::lifting: return "lifting";
    case RigState::levitating: return "levitating";
    case RigState::identifying: return "identifying";
    case RigState::rotating: return "rotating";
    case RigState::landing: return "landing";
    case RigState::tripped: return "tripped";
  }
  return "unknown";
}

const char* to_string(TripCause cause) {
  switch (cause) {
    case TripCause::none: return "none";
    case TripCause::position_limit: return "position_limit";
    case TripCause::overcurrent: return "overcurrent";
    case TripCause::overruns: return "overruns";
    case TripCause::bus_fault: return "bus_fault";
    case TripCause::drive_fault: return "drive_fault";
    case TripCause::sensor_fault: return "sensor_fault";
    case TripCause::non_finite: return "non_finite";
    case TripCause::lift_timeout: return "lift_timeout";
    case TripCause::commanded: return "commanded";
    case TripCause::speed_limit: return "speed_limit";
    case TripCause::drive_lost: return "drive_lost";
  }
  return "unknown";
}

}  // namespace rt::control
