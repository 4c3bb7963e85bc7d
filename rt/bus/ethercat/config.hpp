#pragma once
/// @file
/// Plain description of the EtherCAT segment: slave identities and the fixed PDO layout.
///
/// Parsed from config/ethercat.json by the `cfg` library (config/loader/ethercat_config.cpp) so that
/// rt/ stays free of JSON. The same struct drives both sides: the master checks the identities it
/// reads from each slave's SII against it, and the emulated slaves generate their SII from it.

#include <cstdint>
#include <string>
#include <vector>

#include "rt/bus/process_image.hpp"

namespace rt::bus::ethercat {

/// What a slave carries in the process image.
enum class SlaveRole : std::uint8_t {
  sensor,         ///< the sensor terminal (SensorInputs, no outputs)
  axial,          ///< drive DriveIndex::axial
  levitation_d,   ///< drive DriveIndex::levitation_d
  levitation_nd,  ///< drive DriveIndex::levitation_nd
  torque_d,       ///< drive DriveIndex::torque_d
  torque_nd,      ///< drive DriveIndex::torque_nd
};

/// "sensor", "axial", ... ; nullptr-free: unknown values map to "unknown".
const char* to_string(SlaveRole role);
/// Parses a role name; returns false (and leaves `role` unchanged) on an unknown name.
bool parse_role(const std::string& name, SlaveRole& role);
/// True for the five drive roles.
constexpr bool is_drive(SlaveRole role) { return role != SlaveRole::sensor; }
/// Drive index of a drive role (undefined for the sensor).
constexpr std::size_t drive_index(SlaveRole role) { return static_cast<std::size_t>(role) - 1; }

/// One slave, in wire order (position 0 is the first slave after the master).
struct SlaveConfig {
  std::string name;                  ///< human-readable name used in error messages
  SlaveRole role = SlaveRole::sensor;
  std::uint32_t vendor_id = 0;       ///< SII word 0x08
  std::uint32_t product_code = 0;    ///< SII word 0x0A
  std::uint32_t revision = 0;        ///< SII word 0x0C
  std::uint32_t serial = 0;          ///< SII word 0x0E (not checked by the master)
  std::uint16_t output_bytes = 0;    ///< RxPDO size (SM2), must match the process image
  std::uint16_t input_bytes = 0;     ///< TxPDO size (SM3), must match the process image
  std::uint16_t sm2_start = 0x1000;  ///< physical start of the output SyncManager
  std::uint16_t sm3_start = 0x1100;  ///< physical start of the input SyncManager
};

/// The whole segment plus the master's cyclic and fault-handling parameters.
struct EthercatConfig {
  std::vector<SlaveConfig> slaves;
  std::uint32_t cycle_us = 50;                   ///< cycle period, µs
  std::uint32_t receive_timeout_us = 20;         ///< how long `exchange` waits for the previous reply, µs
  /// N failed cycles in a row -> safe outputs + trip. The backstop for a loop that does not react:
  /// longer than the loop's own tolerance (rt::control::SupervisorConfig::bus_errors_to_trip, 40),
  /// so a burst the loop rides through does not cut the drives.
  std::uint32_t consecutive_failures_to_trip = 100;
  std::uint32_t bring_up_timeout_ms = 2000;      ///< per AL state transition during bring-up, ms
  std::uint32_t frame_timeout_us = 10000;        ///< reply timeout for acyclic (bring-up) frames, µs (10 retries)
  std::uint32_t watchdog_ms = 100;               ///< slave SM watchdog: OP -> SAFEOP+ERR without outputs, ms
  std::uint32_t logical_base = 0x00010000;       ///< logical address of the process image
};

/// Checks a configuration: exactly one slave per role, PDO sizes equal to the process image
/// (10 B out / 12 B in per drive, 26 B in for the sensor), SM areas inside process RAM and not
/// overlapping, non-zero cycle and thresholds. Returns an empty string when valid, otherwise a
/// message naming the field and its value. Not real-time (allocates).
std::string validate(const EthercatConfig& config);

/// Logical offsets of one slave's data inside the LRW image, which is laid out as the bytes of
/// ProcessOutputs followed by the bytes of ProcessInputs.
struct LogicalLayout {
  std::uint32_t output_offset = 0;  ///< bytes from the start of the image (valid if output_bytes > 0)
  std::uint32_t input_offset = 0;   ///< bytes from the start of the image (valid if input_bytes > 0)
};
inline constexpr std::size_t kOutputImageBytes = kDriveCount * sizeof(DriveOutputs);
inline constexpr std::size_t kInputImageBytes = kDriveCount * sizeof(DriveInputs) + sizeof(SensorInputs);
inline constexpr std::size_t kLogicalImageBytes = kOutputImageBytes + kInputImageBytes;
/// Where a role's PDOs sit in the logical image (independent of wire order).
LogicalLayout logical_layout(SlaveRole role);

}  // namespace rt::bus::ethercat
