#include "rt/bus/ethercat/emulated_esc.hpp"

#include <algorithm>
#include <cstring>

#include "rt/bus/ethercat/sii.hpp"

namespace rt::bus::ethercat {

const char* to_string(AlState state) {
  switch (state) {
    case AlState::none: return "NONE";
    case AlState::init: return "INIT";
    case AlState::pre_op: return "PRE-OP";
    case AlState::bootstrap: return "BOOT";
    case AlState::safe_op: return "SAFE-OP";
    case AlState::op: return "OP";
  }
  return "unknown";
}

const char* al_status_code_text(std::uint16_t code) {
  switch (code) {
    case al_code::no_error: return "no error";
    case al_code::invalid_state_change: return "invalid requested state change";
    case al_code::unknown_state: return "unknown requested state";
    case al_code::bootstrap_not_supported: return "bootstrap not supported";
    case al_code::sm_watchdog: return "sync manager watchdog";
    case al_code::invalid_output_config: return "invalid output configuration";
    case al_code::invalid_input_config: return "invalid input configuration";
    default: return "unspecified error";
  }
}

namespace {
/// Registers the master may not write: identification, DL status, AL status and code, SII data.
bool read_only(std::uint32_t address) {
  return address < 0x0010 || (address >= 0x0110 && address < 0x0120) || (address >= 0x0130 && address < 0x0140) ||
         (address >= 0x0508 && address < 0x0510);
}
}  // namespace

EmulatedEsc::EmulatedEsc(const SlaveConfig& config, double watchdog_s)
    : config_(config), watchdog_s_(watchdog_s), sii_(sii::build(config)) {
  memory_[reg::type] = 0x11;  // an ET1100-like ESC
  memory_[reg::type + 1] = 0x01;
  memory_[reg::fmmus_supported] = 3;
  memory_[reg::syncmanagers_supported] = 4;
  memory_[0x0006] = 4;  // KiB of process RAM
  set_state(AlState::init, false, 0);
}

void EmulatedEsc::set_state(AlState state, bool error, std::uint16_t code) {
  state_ = state;
  error_ = error;
  status_code_ = code;
  put_u16(&memory_[reg::al_status], static_cast<std::uint16_t>(static_cast<std::uint16_t>(state) | (error ? kAlErrorFlag : 0)));
  put_u16(&memory_[reg::al_status_code], code);
}

void EmulatedEsc::inject_error(AlState state, std::uint16_t code) { set_state(state, true, code); }

void EmulatedEsc::fall_back_to_init() {
  std::fill(memory_.begin() + reg::fmmu_base, memory_.begin() + reg::sm_base + 0x80, std::uint8_t{0});
  set_state(AlState::init, false, 0);
}

void EmulatedEsc::advance_time(double dt_s) {
  if (state_ != AlState::op || config_.output_bytes == 0) return;
  since_output_write_s_ += dt_s;
  if (since_output_write_s_ > watchdog_s_) set_state(AlState::safe_op, true, al_code::sm_watchdog);
}

void EmulatedEsc::read_register(std::uint16_t ado, std::uint8_t* data, std::uint16_t length, bool or_into) const {
  for (std::uint32_t i = 0; i < length; ++i) {
    const std::uint32_t a = static_cast<std::uint32_t>(ado) + i;
    const std::uint8_t v = a < memory_.size() ? memory_[a] : 0;
    data[i] = or_into ? static_cast<std::uint8_t>(data[i] | v) : v;
  }
}

void EmulatedEsc::write_register(std::uint16_t ado, const std::uint8_t* data, std::uint16_t length) {
  const std::uint32_t begin = ado;
  const std::uint32_t end = begin + length;
  for (std::uint32_t a = begin; a < end && a < memory_.size(); ++a) {
    if (!read_only(a)) memory_[a] = data[a - begin];
  }
  if (begin <= reg::al_control && end > reg::al_control) on_al_control(get_u16(&memory_[reg::al_control]));
  if (begin <= reg::sii_control && end > reg::sii_control + 1) on_sii_control();
}

void EmulatedEsc::on_sii_control() {
  const std::uint16_t command = get_u16(&memory_[reg::sii_control]);
  if ((command & reg::sii_read_command) == 0) return;
  const std::uint32_t word = get_u16(&memory_[reg::sii_address]);
  std::uint16_t status = 0;
  for (std::uint32_t i = 0; i < 4; ++i) {  // 8-byte read, as ESCs with 64-bit SII data register do
    const std::uint32_t w = word + i;
    const std::uint16_t value = w < sii_.size() ? sii_[w] : 0xFFFF;
    put_u16(&memory_[reg::sii_data + 2 * i], value);
  }
  if (word >= sii_.size()) status |= reg::sii_error_command;
  put_u16(&memory_[reg::sii_control], status);  // done at once: busy bit clear
}

std::uint16_t EmulatedEsc::check_sync_managers() const {
  const auto sm_ok = [&](int n, std::uint16_t start, std::uint16_t length, std::uint8_t control) {
    const std::uint8_t* sm = &memory_[reg::sm_base + 8 * n];
    return get_u16(sm) == start && get_u16(sm + 2) == length && (sm[4] & 0x0F) == (control & 0x0F) && (sm[6] & 1) == 1;
  };
  if (config_.output_bytes > 0 && !sm_ok(2, config_.sm2_start, config_.output_bytes, kSmControlOutputs)) {
    return al_code::invalid_output_config;
  }
  if (config_.input_bytes > 0 && !sm_ok(3, config_.sm3_start, config_.input_bytes, kSmControlInputs)) {
    return al_code::invalid_input_config;
  }
  return al_code::no_error;
}

void EmulatedEsc::on_al_control(std::uint16_t value) {
  const auto requested = static_cast<std::uint8_t>(value & 0x0F);
  const bool ack = (value & kAlErrorFlag) != 0;
  if (error_ && !ack) return;  // an error must be acknowledged before any state change
  if (error_ && ack) set_state(state_, false, 0);
  const auto current = static_cast<std::uint8_t>(state_);
  if (requested == current) return;
  if (requested == static_cast<std::uint8_t>(AlState::bootstrap)) {
    set_state(state_, true, al_code::bootstrap_not_supported);
    return;
  }
  if (requested != 1 && requested != 2 && requested != 4 && requested != 8) {
    set_state(state_, true, al_code::unknown_state);
    return;
  }
  const auto target = static_cast<AlState>(requested);
  if (requested < current) {  // every downward transition is allowed
    set_state(target, false, 0);
    return;
  }
  const bool step_up = (state_ == AlState::init && target == AlState::pre_op) ||
                       (state_ == AlState::pre_op && target == AlState::safe_op) ||
                       (state_ == AlState::safe_op && target == AlState::op);
  if (!step_up) {
    set_state(state_, true, al_code::invalid_state_change);
    return;
  }
  if (target == AlState::safe_op) {
    const std::uint16_t code = check_sync_managers();
    if (code != al_code::no_error) {
      set_state(state_, true, code);
      return;
    }
  }
  if (target == AlState::op) since_output_write_s_ = 0.0;
  set_state(target, false, 0);
}

bool EmulatedEsc::logical(Datagram& d, bool allow_read, bool allow_write, bool& wrote) {
  bool read = false;
  wrote = false;
  const std::uint64_t d_begin = d.address;
  const std::uint64_t d_end = d_begin + d.length;
  const bool inputs_enabled = (state_ == AlState::safe_op || state_ == AlState::op) && !error_;
  const bool outputs_enabled = state_ == AlState::op && !error_;
  for (int n = 0; n < memory_[reg::fmmus_supported]; ++n) {
    const std::uint8_t* f = &memory_[reg::fmmu_base + 16 * n];
    if ((f[12] & 1) == 0) continue;
    const std::uint64_t f_begin = get_u32(f);
    const std::uint64_t f_end = f_begin + get_u16(f + 4);
    const std::uint16_t phys = get_u16(f + 8);
    const std::uint8_t type = f[11];
    const std::uint64_t begin = std::max(d_begin, f_begin);
    const std::uint64_t end = std::min(d_end, f_end);
    if (begin >= end) continue;
    const auto count = static_cast<std::size_t>(end - begin);
    const std::size_t p = phys + static_cast<std::size_t>(begin - f_begin);
    if (p < reg::process_ram || p + count > memory_.size()) continue;  // FMMU into registers is not served
    std::uint8_t* frame_bytes = d.data + (begin - d_begin);
    if ((type & kFmmuRead) && allow_read && inputs_enabled) {
      std::memcpy(frame_bytes, &memory_[p], count);
      read = true;
    }
    if ((type & kFmmuWrite) && allow_write && outputs_enabled) {
      std::memcpy(&memory_[p], frame_bytes, count);
      wrote = true;
    }
  }
  if (wrote) since_output_write_s_ = 0.0;
  return read;
}

void EmulatedEsc::handle(Datagram& d) {
  if (bypassed_) return;
  std::uint16_t wkc = d.wkc();
  const std::uint16_t adp = d.adp();
  const std::uint16_t ado = d.ado();
  const bool me_by_position = adp == 0;
  const bool me_by_station = adp == station_address();
  switch (d.command) {
    case Command::aprd:
    case Command::fprd:
      if (d.command == Command::aprd ? me_by_position : me_by_station) {
        read_register(ado, d.data, d.length, false);
        ++wkc;
      }
      break;
    case Command::apwr:
    case Command::fpwr:
      if (d.command == Command::apwr ? me_by_position : me_by_station) {
        write_register(ado, d.data, d.length);
        ++wkc;
      }
      break;
    case Command::aprw:
    case Command::fprw:
      if (d.command == Command::aprw ? me_by_position : me_by_station) {
        std::array<std::uint8_t, kMaxDatagramDataBytes> incoming;
        std::memcpy(incoming.data(), d.data, d.length);
        read_register(ado, d.data, d.length, false);
        write_register(ado, incoming.data(), d.length);
        wkc = static_cast<std::uint16_t>(wkc + 3);
      }
      break;
    case Command::brd:
      read_register(ado, d.data, d.length, true);
      ++wkc;
      break;
    case Command::bwr:
      write_register(ado, d.data, d.length);
      ++wkc;
      break;
    case Command::brw: {
      std::array<std::uint8_t, kMaxDatagramDataBytes> incoming;
      std::memcpy(incoming.data(), d.data, d.length);
      read_register(ado, d.data, d.length, true);
      write_register(ado, incoming.data(), d.length);
      wkc = static_cast<std::uint16_t>(wkc + 3);
      break;
    }
    case Command::armw:
    case Command::frmw:
      if (d.command == Command::armw ? me_by_position : me_by_station) {
        read_register(ado, d.data, d.length, false);
      } else {
        write_register(ado, d.data, d.length);
      }
      ++wkc;
      break;
    case Command::lrd:
    case Command::lwr:
    case Command::lrw: {
      bool wrote = false;
      const bool read = logical(d, d.command != Command::lwr, d.command != Command::lrd, wrote);
      if (d.command == Command::lrd) {
        wkc = static_cast<std::uint16_t>(wkc + (read ? 1 : 0));
      } else if (d.command == Command::lwr) {
        wkc = static_cast<std::uint16_t>(wkc + (wrote ? 1 : 0));
      } else {
        wkc = static_cast<std::uint16_t>(wkc + (read ? 1 : 0) + (wrote ? 2 : 0));
      }
      break;
    }
    case Command::nop:
      break;
  }
  // Position-addressed and broadcast commands increment ADP in every slave they pass.
  switch (d.command) {
    case Command::aprd: case Command::apwr: case Command::aprw: case Command::armw:
    case Command::brd: case Command::bwr: case Command::brw:
      d.set_adp(static_cast<std::uint16_t>(adp + 1));
      break;
    default:
      break;
  }
  d.set_wkc(wkc);
}

}  // namespace rt::bus::ethercat
