#pragma once
/// @file
/// The CiA 402 device state machine of one simulated drive (objects 0x6040 controlword,
/// 0x6041 statusword, 0x603F error code). One transition per cycle at most, as a real drive
/// evaluates its controlword once per process-data cycle:
///
///   switch_on_disabled --shutdown(…0110)--> ready_to_switch_on --switch_on(…0111)--> switched_on
///   switched_on --enable_operation(…1111)--> operation_enabled
///   enable_operation received in ready_to_switch_on first switches on (next cycle: enabled)
///   operation_enabled --switch_on--> switched_on, --shutdown--> ready_to_switch_on
///   any powered state --disable_voltage(…xx0x)--> switch_on_disabled
///   operation_enabled --quick_stop(…x01x)--> quick_stop_active --(currents zero)--> switch_on_disabled
///   quick_stop_active --enable_operation--> operation_enabled
///   any state --fault--> fault --rising edge of bit 7 (fault reset)--> switch_on_disabled
///
/// Statusword values satisfy the masked comparisons of rt/bus/process_image.hpp; bit 4 (voltage
/// enabled) is set in the powered states and bit 9 (remote) always.

#include <cstdint>

namespace rt::twin {

enum class Cia402State : std::uint8_t {
  switch_on_disabled,
  ready_to_switch_on,
  switched_on,
  operation_enabled,
  quick_stop_active,
  fault,
};

const char* to_string(Cia402State state);

class Cia402StateMachine {
 public:
  /// Evaluates one controlword (once per cycle).
  void on_controlword(std::uint16_t controlword);
  /// Enters `fault` with the given error code (drive-internal fault or injected).
  void raise_fault(std::uint16_t error_code);
  /// Called by the drive when a quick stop has brought the currents to zero.
  void quick_stop_complete();

  Cia402State state() const { return state_; }
  std::uint16_t statusword() const;
  std::uint16_t error_code() const { return error_code_; }
  /// True when the inverter modulates (current control active).
  bool inverter_enabled() const {
    return state_ == Cia402State::operation_enabled || state_ == Cia402State::quick_stop_active;
  }

 private:
  Cia402State state_ = Cia402State::switch_on_disabled;
  std::uint16_t error_code_ = 0;
  std::uint16_t previous_controlword_ = 0;
};

}  // namespace rt::twin
