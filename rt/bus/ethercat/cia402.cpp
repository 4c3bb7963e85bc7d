#include "rt/bus/ethercat/cia402.hpp"

#include "rt/bus/process_image.hpp"

namespace rt::bus::ethercat::cia402 {

const char* to_string(State state) {
  switch (state) {
    case State::not_ready_to_switch_on: return "not ready to switch on";
    case State::switch_on_disabled: return "switch on disabled";
    case State::ready_to_switch_on: return "ready to switch on";
    case State::switched_on: return "switched on";
    case State::operation_enabled: return "operation enabled";
    case State::quick_stop_active: return "quick stop active";
    case State::fault_reaction_active: return "fault reaction active";
    case State::fault: return "fault";
  }
  return "unknown";
}

State decode(std::uint16_t sw) {
  if ((sw & 0x4F) == 0x00) return State::not_ready_to_switch_on;
  if ((sw & 0x4F) == statusword::switch_on_disabled) return State::switch_on_disabled;
  if ((sw & 0x4F) == 0x0F) return State::fault_reaction_active;
  if ((sw & 0x4F) == statusword::fault) return State::fault;
  switch (sw & statusword::mask_long) {
    case statusword::ready_to_switch_on: return State::ready_to_switch_on;
    case statusword::switched_on: return State::switched_on;
    case statusword::operation_enabled: return State::operation_enabled;
    case statusword::quick_stop_active: return State::quick_stop_active;
    default: return State::not_ready_to_switch_on;
  }
}

std::uint16_t statusword_for(State state) {
  switch (state) {
    case State::not_ready_to_switch_on: return 0x0000;
    case State::switch_on_disabled: return statusword::switch_on_disabled;
    case State::ready_to_switch_on: return statusword::ready_to_switch_on;
    case State::switched_on: return statusword::switched_on;
    case State::operation_enabled: return statusword::operation_enabled;
    case State::quick_stop_active: return statusword::quick_stop_active;
    case State::fault_reaction_active: return 0x000F;
    case State::fault: return statusword::fault;
  }
  return 0;
}

std::uint16_t controlword_toward_enabled(std::uint16_t sw, std::uint16_t previous) {
  switch (decode(sw)) {
    case State::fault: return (previous & controlword::fault_reset) ? controlword::disable_voltage : controlword::fault_reset;
    case State::switch_on_disabled: return controlword::shutdown;
    case State::ready_to_switch_on: return controlword::switch_on;
    case State::switched_on:
    case State::operation_enabled:
    case State::quick_stop_active: return controlword::enable_operation;
    case State::not_ready_to_switch_on:
    case State::fault_reaction_active: return controlword::disable_voltage;
  }
  return controlword::disable_voltage;
}

void Drive::inject_fault(std::uint16_t error_code) {
  state_ = State::fault;
  error_code_ = error_code;
}

void Drive::apply(std::uint16_t cw) {
  const bool reset_edge = (cw & 0x80) != 0 && (previous_controlword_ & 0x80) == 0;
  previous_controlword_ = cw;
  if (state_ == State::fault) {
    if (reset_edge) {
      state_ = State::switch_on_disabled;
      error_code_ = 0;
    }
    return;
  }
  if (cw & 0x80) return;  // reset bit outside FAULT: no command
  const bool disable_voltage = (cw & 0x82) == 0x00;
  const bool quick_stop = (cw & 0x86) == 0x02;
  const bool shutdown = (cw & 0x87) == 0x06;
  const bool switch_on = (cw & 0x8F) == 0x07;
  const bool enable = (cw & 0x8F) == 0x0F;
  switch (state_) {
    case State::switch_on_disabled:
      if (shutdown) state_ = State::ready_to_switch_on;
      break;
    case State::ready_to_switch_on:
      if (switch_on) state_ = State::switched_on;
      else if (disable_voltage || quick_stop) state_ = State::switch_on_disabled;
      break;
    case State::switched_on:
      if (enable) state_ = State::operation_enabled;
      else if (shutdown) state_ = State::ready_to_switch_on;
      else if (disable_voltage || quick_stop) state_ = State::switch_on_disabled;
      break;
    case State::operation_enabled:
      if (switch_on) state_ = State::switched_on;
      else if (shutdown) state_ = State::ready_to_switch_on;
      else if (quick_stop) state_ = State::quick_stop_active;
      else if (disable_voltage) state_ = State::switch_on_disabled;
      break;
    case State::quick_stop_active:
      if (enable) state_ = State::operation_enabled;
      else if (disable_voltage) state_ = State::switch_on_disabled;
      break;
    case State::not_ready_to_switch_on:
    case State::fault_reaction_active:
    case State::fault:
      break;
  }
}

}  // namespace rt::bus::ethercat::cia402
