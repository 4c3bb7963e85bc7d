#pragma once
// Faults the virtual rig injects on request, one command per line (read from stdin with
// --commands-on-stdin), so one rig process can serve a whole fault matrix:
//
//   drop-replies N        the next N process-data frames are processed (the drives and the twin
//                         take their cycle) but their replies are lost on the way back
//   drop-frames N         the next N frames are lost on the way to the slaves (nothing processes them)
//   short-wkc N           the sensor terminal lets the next N frames pass unprocessed (WKC one short)
//   slave-error P         slave P (wire position 0..5) raises an AL error: SAFE-OP+ERR, code 0x001A
//   drive-fault K [CODE]  drive K (rt::bus::DriveIndex 0..4) faults with CODE (default 0x2310)
//   overcurrent K         drive K's current control runs away until its protection trips (twin only)
//
// Numbers are decimal or 0x-hexadecimal and must convert whole.
#include <cstdint>
#include <string>

namespace ecat_tools {

struct FaultCommand {
  enum class Kind : std::uint8_t { drop_replies, drop_frames, short_wkc, slave_error, drive_fault, overcurrent };
  Kind kind = Kind::drop_replies;
  std::uint32_t count = 0;      ///< frames (drop-replies, drop-frames, short-wkc)
  std::uint32_t target = 0;     ///< slave position or drive index
  std::uint16_t code = 0x2310;  ///< drive-fault error code
};

/// Parses one line into `out`. Returns "" on success, otherwise what is wrong with the line.
std::string parse_fault_command(const std::string& line, FaultCommand& out);

}  // namespace ecat_tools
