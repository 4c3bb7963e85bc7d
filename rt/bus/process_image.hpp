#pragma once
/// @file
/// The cyclic process image exchanged with the rig every 50 µs cycle.
///
/// The layout mirrors the real machine's EtherCAT process data byte for byte: five drives
/// (axial bearing; D-end and ND-end levitation; D-end and ND-end torque) and one sensor terminal.
/// Every bus implementation (SimBus over the digital twin, the EtherCAT master) reads and writes
/// exactly these structures, so nothing above the bus knows which one is in use.
///
/// Units on the wire are integers, as on the real drives: currents in mA, positions in nm,
/// the encoder angle in counts of a 2^16-count-per-revolution encoder. The helpers at the end
/// convert to SI for the layers above.
///
/// Sign and frame conventions:
/// - Levitation drives take and report currents in the rotor (dq) frame of their suspension
///   winding: `current_a` = d, `current_b` = q. The xy <-> dq transformation with the encoder
///   angle is done by the loop (paper Fig. 7), not by the drive.
/// - Torque drives: `current_a` = d, `current_b` = q of the torque winding.
/// - The axial drive uses `current_a` only (the axial bearing's control current); `current_b` = 0.
/// - Positions: x horizontal, y vertical (gravity along -y), z axial; D = drive end, ND = non-drive end.

#include <array>
#include <cstddef>
#include <cstdint>

namespace rt::bus {

/// Index of each drive in the process image (the EtherCAT slave order after the sensor terminal).
enum class DriveIndex : std::uint8_t {
  axial = 0,
  levitation_d = 1,
  levitation_nd = 2,
  torque_d = 3,
  torque_nd = 4,
};
inline constexpr std::size_t kDriveCount = 5;
/// "axial", "levitation_d", "levitation_nd", "torque_d", "torque_nd".
const char* to_string(DriveIndex drive);
/// The drives that hold the rotor up (axial bearing, both levitation windings). A fault of one of
/// them while currents flow means the rotor cannot be held; the torque drives only spin it.
constexpr bool carries_rotor(DriveIndex drive) {
  return drive == DriveIndex::axial || drive == DriveIndex::levitation_d || drive == DriveIndex::levitation_nd;
}
/// Marks "no drive" where a drive index is optional (events, trips).
inline constexpr std::uint8_t kNoDrive = 0xFF;

/// Index of each position channel of the sensor terminal.
enum class PositionChannel : std::uint8_t { x_d = 0, y_d = 1, x_nd = 2, y_nd = 3, z = 4 };
inline constexpr std::size_t kPositionChannelCount = 5;

/// CiA 402 controlword bits used by the drives (object 0x6040).
namespace controlword {
inline constexpr std::uint16_t shutdown = 0x0006;
inline constexpr std::uint16_t switch_on = 0x0007;
inline constexpr std::uint16_t enable_operation = 0x000F;
inline constexpr std::uint16_t disable_voltage = 0x0000;
inline constexpr std::uint16_t quick_stop = 0x0002;
inline constexpr std::uint16_t fault_reset = 0x0080;
}  // namespace controlword

/// CiA 402 statusword values after masking (object 0x6041).
namespace statusword {
inline constexpr std::uint16_t mask_short = 0x004F;
inline constexpr std::uint16_t mask_long = 0x006F;
inline constexpr std::uint16_t switch_on_disabled = 0x0040;  // & mask_short
inline constexpr std::uint16_t ready_to_switch_on = 0x0021;  // & mask_long
inline constexpr std::uint16_t switched_on = 0x0023;         // & mask_long
inline constexpr std::uint16_t operation_enabled = 0x0027;   // & mask_long
inline constexpr std::uint16_t quick_stop_active = 0x0007;   // & mask_long
inline constexpr std::uint16_t fault = 0x0008;               // & mask_short
}  // namespace statusword

/// A drive reports a fault: the statusword's fault state, or a non-zero error code (0x603F).
constexpr bool drive_in_fault(std::uint16_t statusword_value, std::uint16_t error_code) {
  return (statusword_value & statusword::mask_short) == statusword::fault || error_code != 0;
}

#pragma pack(push, 1)
/// RxPDO of one drive (master -> drive), 10 bytes.
struct DriveOutputs {
  std::uint16_t controlword;       ///< CiA 402 controlword
  std::int32_t current_ref_a_ma;   ///< d-axis (or axial) current reference, mA
  std::int32_t current_ref_b_ma;   ///< q-axis current reference, mA
};

/// TxPDO of one drive (drive -> master), 12 bytes.
struct DriveInputs {
  std::uint16_t statusword;        ///< CiA 402 statusword
  std::uint16_t error_code;        ///< 0 = no fault (object 0x603F)
  std::int32_t current_a_ma;       ///< measured d-axis (or axial) current, mA
  std::int32_t current_b_ma;       ///< measured q-axis current, mA
};

/// TxPDO of the sensor terminal (terminal -> master), 26 bytes.
struct SensorInputs {
  std::int32_t position_nm[kPositionChannelCount];  ///< eddy-current sensors, nm (PositionChannel order)
  std::uint32_t encoder_counts;                     ///< rotor angle, 65536 counts per revolution, wraps
  std::uint16_t status;                             ///< 0 = all sensors valid; bit n = channel n invalid
};
#pragma pack(pop)

static_assert(sizeof(DriveOutputs) == 10);
static_assert(sizeof(DriveInputs) == 12);
static_assert(sizeof(SensorInputs) == 26);

/// Everything the master writes in one cycle.
struct ProcessOutputs {
  std::array<DriveOutputs, kDriveCount> drives{};
};

/// Everything the master reads in one cycle.
struct ProcessInputs {
  std::array<DriveInputs, kDriveCount> drives{};
  SensorInputs sensors{};
};

inline constexpr std::uint32_t kEncoderCountsPerRev = 65536;

// --- SI conversions (real-time safe, no allocation) --------------------------------------------

inline constexpr double milliamps_to_amps(std::int32_t ma) { return static_cast<double>(ma) * 1e-3; }
inline constexpr double nanometres_to_metres(std::int32_t nm) { return static_cast<double>(nm) * 1e-9; }
inline constexpr double encoder_counts_to_radians(std::uint32_t counts) {
  return static_cast<double>(counts % kEncoderCountsPerRev) * (2.0 * 3.14159265358979323846 / kEncoderCountsPerRev);
}
/// Rounds to the nearest mA and saturates to the int32 range (non-finite -> 0).
std::int32_t amps_to_milliamps(double amps);
/// Rounds to the nearest nm and saturates to the int32 range (non-finite -> 0).
std::int32_t metres_to_nanometres(double metres);
/// Maps an angle in radians (any value) to encoder counts in [0, 65536).
std::uint32_t radians_to_encoder_counts(double radians);

}  // namespace rt::bus
