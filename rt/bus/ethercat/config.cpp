#include "rt/bus/ethercat/config.hpp"

#include <array>
#include <cstdio>

namespace rt::bus::ethercat {
namespace {
constexpr std::array<const char*, 6> kRoleNames = {"sensor",        "axial",    "levitation_d",
                                                   "levitation_nd", "torque_d", "torque_nd"};
constexpr std::uint16_t kProcessRamStart = 0x1000;
constexpr std::uint32_t kProcessRamEnd = 0x2000;  // emulated ESCs have 4 KiB of process RAM

std::string hex(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%04X", v);
  return buf;
}
}  // namespace

const char* to_string(SlaveRole role) {
  const auto i = static_cast<std::size_t>(role);
  return i < kRoleNames.size() ? kRoleNames[i] : "unknown";
}

bool parse_role(const std::string& name, SlaveRole& role) {
  for (std::size_t i = 0; i < kRoleNames.size(); ++i) {
    if (name == kRoleNames[i]) {
      role = static_cast<SlaveRole>(i);
      return true;
    }
  }
  return false;
}

LogicalLayout logical_layout(SlaveRole role) {
  LogicalLayout layout;
  if (role == SlaveRole::sensor) {
    layout.input_offset = static_cast<std::uint32_t>(kOutputImageBytes + kDriveCount * sizeof(DriveInputs));
  } else {
    const auto k = static_cast<std::uint32_t>(drive_index(role));
    layout.output_offset = k * static_cast<std::uint32_t>(sizeof(DriveOutputs));
    layout.input_offset = static_cast<std::uint32_t>(kOutputImageBytes) + k * static_cast<std::uint32_t>(sizeof(DriveInputs));
  }
  return layout;
}

std::string validate(const EthercatConfig& config) {
  if (config.slaves.size() != kDriveCount + 1) {
    return "slaves: expected " + std::to_string(kDriveCount + 1) + " entries (5 drives, 1 sensor), got " +
           std::to_string(config.slaves.size());
  }
  std::array<int, 6> seen{};
  for (std::size_t i = 0; i < config.slaves.size(); ++i) {
    const SlaveConfig& s = config.slaves[i];
    const std::string where = "slaves[" + std::to_string(i) + "] (" + s.name + ")";
    const auto r = static_cast<std::size_t>(s.role);
    if (r >= seen.size()) return where + ".role: unknown role";
    if (seen[r]++ != 0) return where + ".role: \"" + to_string(s.role) + "\" appears twice";
    const std::uint16_t want_out = is_drive(s.role) ? sizeof(DriveOutputs) : 0;
    const std::uint16_t want_in = is_drive(s.role) ? sizeof(DriveInputs) : sizeof(SensorInputs);
    if (s.output_bytes != want_out) {
      return where + ".output_bytes: " + std::to_string(s.output_bytes) + " does not match the process image (" +
             std::to_string(want_out) + ")";
    }
    if (s.input_bytes != want_in) {
      return where + ".input_bytes: " + std::to_string(s.input_bytes) + " does not match the process image (" +
             std::to_string(want_in) + ")";
    }
    if (s.output_bytes > 0 && (s.sm2_start < kProcessRamStart || s.sm2_start + s.output_bytes > kProcessRamEnd)) {
      return where + ".sm2_start: " + hex(s.sm2_start) + " is outside process RAM 0x1000..0x1FFF";
    }
    if (s.sm3_start < kProcessRamStart || s.sm3_start + s.input_bytes > kProcessRamEnd) {
      return where + ".sm3_start: " + hex(s.sm3_start) + " is outside process RAM 0x1000..0x1FFF";
    }
    if (s.output_bytes > 0 && s.sm2_start < s.sm3_start + s.input_bytes && s.sm3_start < s.sm2_start + s.output_bytes) {
      return where + ".sm3_start: " + hex(s.sm3_start) + " overlaps the output area at sm2_start " + hex(s.sm2_start);
    }
    if (s.vendor_id == 0) return where + ".vendor_id: must be non-zero";
  }
  if (config.cycle_us < 10 || config.cycle_us > 100000) {
    return "cycle_us: " + std::to_string(config.cycle_us) + " outside 10..100000";
  }
  if (config.receive_timeout_us >= config.cycle_us) {
    return "receive_timeout_us: " + std::to_string(config.receive_timeout_us) + " must be shorter than cycle_us (" +
           std::to_string(config.cycle_us) + ")";
  }
  if (config.consecutive_failures_to_trip == 0) return "consecutive_failures_to_trip: must be at least 1";
  if (config.bring_up_timeout_ms == 0) return "bring_up_timeout_ms: must be at least 1";
  if (config.frame_timeout_us == 0) return "frame_timeout_us: must be at least 1";
  if (config.watchdog_ms == 0) return "watchdog_ms: must be at least 1";
  if (config.logical_base > 0xFFFFFFFFu - kLogicalImageBytes) return "logical_base: " + hex(config.logical_base) + " too high";
  return {};
}

}  // namespace rt::bus::ethercat
