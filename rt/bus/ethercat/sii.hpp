#pragma once
/// @file
/// SII (slave information interface, the ESC's EEPROM) contents generated from the configuration.
///
/// Word layout (ETG.2010): 0x00..0x06 ESC configuration area, 0x07 its CRC-8 (poly 0x07, init 0xFF,
/// over bytes 0..13), 0x08/0x0A/0x0C/0x0E vendor, product, revision, serial (32-bit each),
/// 0x3E size, 0x3F version, then categories from word 0x40: each `type(1 word) size(1 word, in words)
/// data`; 10 strings, 30 general, 40 FMMU, 41 SyncManager, 0xFFFF end.

#include <cstdint>
#include <vector>

#include "rt/bus/ethercat/config.hpp"

namespace rt::bus::ethercat::sii {

inline constexpr std::uint16_t word_vendor = 0x08;
inline constexpr std::uint16_t word_product = 0x0A;
inline constexpr std::uint16_t word_revision = 0x0C;
inline constexpr std::uint16_t word_serial = 0x0E;
inline constexpr std::uint16_t word_first_category = 0x40;
inline constexpr std::uint16_t category_strings = 10;
inline constexpr std::uint16_t category_general = 30;
inline constexpr std::uint16_t category_fmmu = 40;
inline constexpr std::uint16_t category_sync_manager = 41;
inline constexpr std::uint16_t category_end = 0xFFFF;
inline constexpr std::uint8_t sm_type_outputs = 3;
inline constexpr std::uint8_t sm_type_inputs = 4;

/// CRC-8 of the configuration area (polynomial x^8+x^2+x+1, initial value 0xFF).
std::uint8_t config_area_crc(const std::uint8_t* bytes, std::size_t count);

/// The SII image of one slave (not real-time: allocates once at slave construction).
std::vector<std::uint16_t> build(const SlaveConfig& slave);

}  // namespace rt::bus::ethercat::sii
