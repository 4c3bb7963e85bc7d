#pragma once
/// @file
/// ESC register addresses and AL constants shared by the master and the emulated slaves
/// (ETG.1000.4 / ESC datasheet section II numbering).

#include <cstdint>

namespace rt::bus::ethercat::reg {

inline constexpr std::uint16_t type = 0x0000;
inline constexpr std::uint16_t fmmus_supported = 0x0004;
inline constexpr std::uint16_t syncmanagers_supported = 0x0005;
inline constexpr std::uint16_t station_address = 0x0010;
inline constexpr std::uint16_t al_control = 0x0120;
inline constexpr std::uint16_t al_status = 0x0130;
inline constexpr std::uint16_t al_status_code = 0x0134;
inline constexpr std::uint16_t sii_control = 0x0502;  ///< control/status word; 0x0504 address; 0x0508 data
inline constexpr std::uint16_t sii_address = 0x0504;
inline constexpr std::uint16_t sii_data = 0x0508;
inline constexpr std::uint16_t fmmu_base = 0x0600;    ///< 16 B per FMMU
inline constexpr std::uint16_t sm_base = 0x0800;      ///< 8 B per SyncManager
inline constexpr std::uint16_t process_ram = 0x1000;
inline constexpr std::uint32_t memory_bytes = 0x2000; ///< emulated ESC: 4 KiB registers + 4 KiB process RAM

inline constexpr std::uint16_t sii_read_command = 0x0100;
inline constexpr std::uint16_t sii_busy = 0x8000;
inline constexpr std::uint16_t sii_error_command = 0x2000;

}  // namespace rt::bus::ethercat::reg

namespace rt::bus::ethercat {

/// AL states (register 0x0130 bits 0..3); bit 4 is the error indication / acknowledge bit.
enum class AlState : std::uint8_t { none = 0, init = 1, pre_op = 2, bootstrap = 3, safe_op = 4, op = 8 };
inline constexpr std::uint16_t kAlErrorFlag = 0x0010;
const char* to_string(AlState state);

/// AL status codes used here (ETG.1000.6 table 11).
namespace al_code {
inline constexpr std::uint16_t no_error = 0x0000;
inline constexpr std::uint16_t invalid_state_change = 0x0011;
inline constexpr std::uint16_t unknown_state = 0x0012;
inline constexpr std::uint16_t bootstrap_not_supported = 0x0013;
inline constexpr std::uint16_t sm_watchdog = 0x001B;
inline constexpr std::uint16_t invalid_output_config = 0x001D;
inline constexpr std::uint16_t invalid_input_config = 0x001E;
}  // namespace al_code
/// Text of an AL status code ("invalid output configuration", ...).
const char* al_status_code_text(std::uint16_t code);

/// SyncManager control byte: buffered (3-buffer) mode; direction written by the master (outputs)
/// or read by the master (inputs). Bit 6 (PDI IRQ) / bit 5 (ECAT IRQ) as commonly configured.
inline constexpr std::uint8_t kSmControlOutputs = 0x64;
inline constexpr std::uint8_t kSmControlInputs = 0x20;
inline constexpr std::uint8_t kFmmuRead = 0x01;   ///< FMMU type: master reads (inputs)
inline constexpr std::uint8_t kFmmuWrite = 0x02;  ///< FMMU type: master writes (outputs)

}  // namespace rt::bus::ethercat
