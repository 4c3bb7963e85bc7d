#pragma once
/// @file
/// CiA 402 (IEC 61800-7-201) power drive state machine: the device side (used by the emulated
/// drives) and the master side (decoding statuswords, choosing the controlword toward "operation
/// enabled"). Controlword commands are recognised by their masks:
///   shutdown xxxx x110 (mask 0x87 = 0x06), switch on xxxx 0111 (0x8F = 0x07),
///   enable operation xxxx 1111 (0x8F = 0x0F), disable voltage xxxx xx0x (0x82 = 0x00),
///   quick stop xxxx x01x (0x86 = 0x02), fault reset: rising edge of bit 7.

#include <cstdint>

namespace rt::bus::ethercat::cia402 {

enum class State : std::uint8_t {
  not_ready_to_switch_on,
  switch_on_disabled,
  ready_to_switch_on,
  switched_on,
  operation_enabled,
  quick_stop_active,
  fault_reaction_active,
  fault,
};
const char* to_string(State state);

/// Decodes a statusword (masks 0x4F / 0x6F of object 0x6041).
State decode(std::uint16_t statusword);
/// Statusword value that reports `state`.
std::uint16_t statusword_for(State state);
/// Master side: the controlword that moves a drive reporting `statusword` one step toward
/// "operation enabled" (fault -> fault reset, alternating with 0 so the reset bit has a rising edge).
std::uint16_t controlword_toward_enabled(std::uint16_t statusword, std::uint16_t previous_controlword);

/// Device-side state machine of one drive.
class Drive {
 public:
  /// Applies one controlword (called once per cycle).
  void apply(std::uint16_t controlword);
  /// Local fault (overcurrent, DC-link, ...): the drive goes to FAULT with `error_code` (0x603F).
  void inject_fault(std::uint16_t error_code);
  State state() const { return state_; }
  std::uint16_t statusword() const { return statusword_for(state_); }
  std::uint16_t error_code() const { return error_code_; }
  bool power_enabled() const { return state_ == State::operation_enabled; }

 private:
  State state_ = State::switch_on_disabled;
  std::uint16_t error_code_ = 0;
  std::uint16_t previous_controlword_ = 0;
};

}  // namespace rt::bus::ethercat::cia402
