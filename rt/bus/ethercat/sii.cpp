#include "rt/bus/ethercat/sii.hpp"

#include "rt/bus/ethercat/registers.hpp"

namespace rt::bus::ethercat::sii {

std::uint8_t config_area_crc(const std::uint8_t* bytes, std::size_t count) {
  std::uint8_t crc = 0xFF;
  for (std::size_t i = 0; i < count; ++i) {
    crc ^= bytes[i];
    for (int b = 0; b < 8; ++b) crc = static_cast<std::uint8_t>((crc & 0x80) ? (crc << 1) ^ 0x07 : (crc << 1));
  }
  return crc;
}

namespace {
void put32(std::vector<std::uint16_t>& w, std::size_t at, std::uint32_t v) {
  w[at] = static_cast<std::uint16_t>(v & 0xFFFF);
  w[at + 1] = static_cast<std::uint16_t>(v >> 16);
}
void push_bytes(std::vector<std::uint16_t>& w, const std::vector<std::uint8_t>& bytes) {
  for (std::size_t i = 0; i < bytes.size(); i += 2) {
    const std::uint8_t lo = bytes[i];
    const std::uint8_t hi = i + 1 < bytes.size() ? bytes[i + 1] : 0;
    w.push_back(static_cast<std::uint16_t>(lo | (hi << 8)));
  }
}
void push_category(std::vector<std::uint16_t>& w, std::uint16_t type, std::vector<std::uint8_t> bytes) {
  if (bytes.size() % 2 != 0) bytes.push_back(0);
  w.push_back(type);
  w.push_back(static_cast<std::uint16_t>(bytes.size() / 2));
  push_bytes(w, bytes);
}
void push_sm(std::vector<std::uint8_t>& b, std::uint16_t start, std::uint16_t length, std::uint8_t control,
             std::uint8_t enable, std::uint8_t type) {
  b.push_back(static_cast<std::uint8_t>(start));
  b.push_back(static_cast<std::uint8_t>(start >> 8));
  b.push_back(static_cast<std::uint8_t>(length));
  b.push_back(static_cast<std::uint8_t>(length >> 8));
  b.push_back(control);
  b.push_back(0);  // status
  b.push_back(enable);
  b.push_back(type);
}
}  // namespace

std::vector<std::uint16_t> build(const SlaveConfig& slave) {
  std::vector<std::uint16_t> w(word_first_category, 0);
  w[0] = 0x0C00;  // PDI control: none (the emulated slave has no PDI); ESC configuration flags
  std::uint8_t area[14];
  for (int i = 0; i < 7; ++i) {
    area[2 * i] = static_cast<std::uint8_t>(w[static_cast<std::size_t>(i)]);
    area[2 * i + 1] = static_cast<std::uint8_t>(w[static_cast<std::size_t>(i)] >> 8);
  }
  w[7] = config_area_crc(area, sizeof area);
  put32(w, word_vendor, slave.vendor_id);
  put32(w, word_product, slave.product_code);
  put32(w, word_revision, slave.revision);
  put32(w, word_serial, slave.serial);
  w[0x3E] = 0x0001;  // EEPROM size: 2 KiB - 1 KiB units minus one
  w[0x3F] = 0x0001;  // SII version

  // Strings: count, then length-prefixed strings (1-based indices).
  std::vector<std::uint8_t> strings{1, static_cast<std::uint8_t>(slave.name.size() > 255 ? 255 : slave.name.size())};
  for (std::size_t i = 0; i < slave.name.size() && i < 255; ++i) strings.push_back(static_cast<std::uint8_t>(slave.name[i]));
  push_category(w, category_strings, strings);

  // General: group, image, order, name string indices, then flags; 32 bytes.
  std::vector<std::uint8_t> general(32, 0);
  general[3] = 1;  // name = string 1
  push_category(w, category_general, general);

  // FMMU usage: 1 outputs, 2 inputs, 0 unused.
  push_category(w, category_fmmu, {static_cast<std::uint8_t>(slave.output_bytes > 0 ? 1 : 0), 2});

  // SyncManagers 0..3: no mailbox (SM0/SM1 unused), SM2 outputs, SM3 inputs.
  std::vector<std::uint8_t> sm;
  push_sm(sm, 0, 0, 0, 0, 0);
  push_sm(sm, 0, 0, 0, 0, 0);
  push_sm(sm, slave.output_bytes > 0 ? slave.sm2_start : 0, slave.output_bytes, kSmControlOutputs,
          slave.output_bytes > 0 ? 1 : 0, slave.output_bytes > 0 ? sm_type_outputs : 0);
  push_sm(sm, slave.sm3_start, slave.input_bytes, kSmControlInputs, 1, sm_type_inputs);
  push_category(w, category_sync_manager, sm);

  w.push_back(category_end);
  return w;
}

}  // namespace rt::bus::ethercat::sii
