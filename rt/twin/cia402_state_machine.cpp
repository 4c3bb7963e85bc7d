#include "rt/twin/cia402_state_machine.hpp"

namespace rt::twin {

const char* to_string(Cia402State state) {
  switch (state) {
    case Cia402State::switch_on_disabled: return "switch_on_disabled";
    case Cia402State::ready_to_switch_on: return "ready_to_switch_on";
    case Cia402State::switched_on: return "switched_on";
    case Cia402State::operation_enabled: return "operation_enabled";
    case Cia402State::quick_stop_active: return "quick_stop_active";
    case Cia402State::fault: return "fault";
  }
  return "unknown";
}

void Cia402StateMachine::on_controlword(std::uint16_t cw) {
  const bool reset_edge = (cw & 0x0080u) != 0 && (previous_controlword_ & 0x0080u) == 0;
  previous_controlword_ = cw;
  if (state_ == Cia402State::fault) {
    if (reset_edge) {
      state_ = Cia402State::switch_on_disabled;
      error_code_ = 0;
    }
    return;
  }
  if ((cw & 0x0080u) != 0) return;  // fault reset outside fault: no command (CiA 402 table)

  const bool disable_voltage = (cw & 0x0002u) == 0;
  const bool quick_stop = (cw & 0x0006u) == 0x0002u;
  const bool shutdown = (cw & 0x0007u) == 0x0006u;
  const bool switch_on = (cw & 0x000Fu) == 0x0007u;
  const bool enable_operation = (cw & 0x000Fu) == 0x000Fu;

  if (disable_voltage) {
    state_ = Cia402State::switch_on_disabled;
    return;
  }
  if (quick_stop) {
    if (state_ == Cia402State::operation_enabled) state_ = Cia402State::quick_stop_active;
    else if (state_ != Cia402State::quick_stop_active) state_ = Cia402State::switch_on_disabled;
    return;
  }
  switch (state_) {
    case Cia402State::switch_on_disabled:
      if (shutdown) state_ = Cia402State::ready_to_switch_on;
      break;
    case Cia402State::ready_to_switch_on:
      if (switch_on || enable_operation) state_ = Cia402State::switched_on;
      break;
    case Cia402State::switched_on:
      if (enable_operation) state_ = Cia402State::operation_enabled;
      else if (shutdown) state_ = Cia402State::ready_to_switch_on;
      break;
    case Cia402State::operation_enabled:
      if (switch_on) state_ = Cia402State::switched_on;
      else if (shutdown) state_ = Cia402State::ready_to_switch_on;
      break;
    case Cia402State::quick_stop_active:
      if (enable_operation) state_ = Cia402State::operation_enabled;
      break;
    case Cia402State::fault:
      break;
  }
}

void Cia402StateMachine::raise_fault(std::uint16_t error_code) {
  state_ = Cia402State::fault;
  error_code_ = error_code;
}

void Cia402StateMachine::quick_stop_complete() {
  if (state_ == Cia402State::quick_stop_active) state_ = Cia402State::switch_on_disabled;
}

std::uint16_t Cia402StateMachine::statusword() const {
  constexpr std::uint16_t voltage_enabled = 0x0010;
  constexpr std::uint16_t remote = 0x0200;
  switch (state_) {
    case Cia402State::switch_on_disabled: return 0x0040 | remote;
    case Cia402State::ready_to_switch_on: return 0x0021 | voltage_enabled | remote;
    case Cia402State::switched_on: return 0x0023 | voltage_enabled | remote;
    case Cia402State::operation_enabled: return 0x0027 | voltage_enabled | remote;
    case Cia402State::quick_stop_active: return 0x0007 | voltage_enabled | remote;
    case Cia402State::fault: return 0x0008 | remote;
  }
  return 0;
}

}  // namespace rt::twin
