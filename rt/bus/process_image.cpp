#include "rt/bus/process_image.hpp"
#include "rt/bus/bus.hpp"

#include <cmath>
#include <limits>

namespace rt::bus {
namespace {
std::int32_t saturating_round(double value) {
  if (!std::isfinite(value)) return 0;
  constexpr double lo = static_cast<double>(std::numeric_limits<std::int32_t>::min());
  constexpr double hi = static_cast<double>(std::numeric_limits<std::int32_t>::max());
  const double r = std::round(value);
  if (r <= lo) return std::numeric_limits<std::int32_t>::min();
  if (r >= hi) return std::numeric_limits<std::int32_t>::max();
  return static_cast<std::int32_t>(r);
}
}  // namespace

std::int32_t amps_to_milliamps(double amps) { return saturating_round(amps * 1e3); }
std::int32_t metres_to_nanometres(double metres) { return saturating_round(metres * 1e9); }

std::uint32_t radians_to_encoder_counts(double radians) {
  if (!std::isfinite(radians)) return 0;
  constexpr double two_pi = 2.0 * 3.14159265358979323846;
  double turns = radians / two_pi;
  turns -= std::floor(turns);
  auto counts = static_cast<std::uint32_t>(std::llround(turns * kEncoderCountsPerRev));
  return counts % kEncoderCountsPerRev;
}

const char* to_string(BusStatus status) {
  switch (status) {
    case BusStatus::ok: return "ok";
    case BusStatus::frame_lost: return "frame_lost";
    case BusStatus::working_counter_low: return "working_counter_low";
    case BusStatus::slave_not_op: return "slave_not_op";
    case BusStatus::link_down: return "link_down";
  }
  return "unknown";
}

const char* to_string(DriveIndex drive) {
  switch (drive) {
    case DriveIndex::axial: return "axial";
    case DriveIndex::levitation_d: return "levitation_d";
    case DriveIndex::levitation_nd: return "levitation_nd";
    case DriveIndex::torque_d: return "torque_d";
    case DriveIndex::torque_nd: return "torque_nd";
  }
  return "unknown";
}

const char* to_string(PlantTime time) {
  switch (time) {
    case PlantTime::continuous: return "continuous";
    case PlantTime::per_exchange: return "per_exchange";
  }
  return "unknown";
}

}  // namespace rt::bus
