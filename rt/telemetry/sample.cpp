#include "rt/telemetry/sample.hpp"

#include <cstring>

namespace rt::telemetry {

namespace {
constexpr std::size_t kPos = offsetof(Sample, position_m);
constexpr std::size_t kRef = offsetof(Sample, current_ref_dq_a);
constexpr std::size_t kMeas = offsetof(Sample, current_meas_dq_a);
constexpr std::size_t kPosRef = offsetof(Sample, reference_m);
constexpr std::size_t d = sizeof(double);

const std::array<Channel, kChannelCount> kTable{{
    {"time_s", "s", offsetof(Sample, time_s), ChannelType::f64},
    {"cycle", "", offsetof(Sample, cycle), ChannelType::u64},
    {"x_d_m", "m", kPos + 0 * d, ChannelType::f64},
    {"y_d_m", "m", kPos + 1 * d, ChannelType::f64},
    {"x_nd_m", "m", kPos + 2 * d, ChannelType::f64},
    {"y_nd_m", "m", kPos + 3 * d, ChannelType::f64},
    {"z_m", "m", offsetof(Sample, axial_position_m), ChannelType::f64},
    {"rotor_angle_rad", "rad", offsetof(Sample, rotor_angle_rad), ChannelType::f64},
    {"speed_rad_s", "rad/s", offsetof(Sample, speed_rad_s), ChannelType::f64},
    {"i_ref_d_d_a", "A", kRef + 0 * d, ChannelType::f64},
    {"i_ref_q_d_a", "A", kRef + 1 * d, ChannelType::f64},
    {"i_ref_d_nd_a", "A", kRef + 2 * d, ChannelType::f64},
    {"i_ref_q_nd_a", "A", kRef + 3 * d, ChannelType::f64},
    {"i_meas_d_d_a", "A", kMeas + 0 * d, ChannelType::f64},
    {"i_meas_q_d_a", "A", kMeas + 1 * d, ChannelType::f64},
    {"i_meas_d_nd_a", "A", kMeas + 2 * d, ChannelType::f64},
    {"i_meas_q_nd_a", "A", kMeas + 3 * d, ChannelType::f64},
    {"i_ref_axial_a", "A", offsetof(Sample, axial_current_ref_a), ChannelType::f64},
    {"i_meas_axial_a", "A", offsetof(Sample, axial_current_meas_a), ChannelType::f64},
    {"i_ref_torque_q_a", "A", offsetof(Sample, torque_current_ref_q_a), ChannelType::f64},
    {"r_x_d_m", "m", kPosRef + 0 * d, ChannelType::f64},
    {"r_y_d_m", "m", kPosRef + 1 * d, ChannelType::f64},
    {"r_x_nd_m", "m", kPosRef + 2 * d, ChannelType::f64},
    {"r_y_nd_m", "m", kPosRef + 3 * d, ChannelType::f64},
    {"state", "", offsetof(Sample, state), ChannelType::u8},
    {"flags", "", offsetof(Sample, flags), ChannelType::u32},
}};
}  // namespace

const std::array<Channel, kChannelCount>& channels() { return kTable; }

double channel_value(const Sample& sample, std::size_t index) {
  if (index >= kChannelCount) return 0.0;
  const Channel& ch = kTable[index];
  const auto* base = reinterpret_cast<const unsigned char*>(&sample) + ch.offset;
  switch (ch.type) {
    case ChannelType::f64: { double v; std::memcpy(&v, base, sizeof v); return v; }
    case ChannelType::u64: { std::uint64_t v; std::memcpy(&v, base, sizeof v); return static_cast<double>(v); }
    case ChannelType::u32: { std::uint32_t v; std::memcpy(&v, base, sizeof v); return static_cast<double>(v); }
    case ChannelType::u8: { std::uint8_t v; std::memcpy(&v, base, sizeof v); return static_cast<double>(v); }
  }
  return 0.0;
}

}  // namespace rt::telemetry
