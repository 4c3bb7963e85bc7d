#include "rt/bus/sim/sim_bus.hpp"

#include <cmath>
#include <stdexcept>

namespace rt::bus::sim {

SimBus::SimBus(const twin::RigSimParameters& parameters, StepMode mode, int extra_pipeline_cycles)
    : twin_(parameters), mode_(mode), extra_pipeline_cycles_(extra_pipeline_cycles) {
  if (extra_pipeline_cycles < 0 || extra_pipeline_cycles > kMaxExtraPipelineCycles) {
    throw std::invalid_argument("SimBus: extra_pipeline_cycles must be 0..4, got " +
                                std::to_string(extra_pipeline_cycles));
  }
  set_output_watchdog_s(0.1);
}

void SimBus::set_output_watchdog_s(double seconds) {
  const double cycle_s = twin_.true_parameters().simulation.cycle_time_s;
  watchdog_cycles_ = seconds > 0.0 ? std::lround(seconds / cycle_s) : 0;
}

void SimBus::deliver(const ProcessOutputs& outputs) {
  cycles_without_outputs_ = 0;
  // Pipeline: the slot written now is applied extra_pipeline_cycles exchanges later.
  pipeline_[static_cast<std::size_t>(pipeline_head_)] = outputs;
  const int apply_index = (pipeline_head_ + 1) % (extra_pipeline_cycles_ + 1);
  twin_.apply_outputs(pipeline_[static_cast<std::size_t>(extra_pipeline_cycles_ == 0 ? pipeline_head_ : apply_index)]);
  pipeline_head_ = apply_index;
}

BusStatus SimBus::exchange(const ProcessOutputs& outputs, ProcessInputs& inputs) {
  if (!link_down_ && (frames_to_drop_ | not_op_exchanges_ | short_wkc_exchanges_) == 0) {  // no fault
    inputs = twin_.inputs();
    deliver(outputs);
    if (mode_ == StepMode::on_exchange) twin_.step();
    return BusStatus::ok;
  }
  BusStatus status = BusStatus::ok;
  bool deliver_outputs = true;
  ProcessOutputs delivered = outputs;
  if (link_down_) {
    status = BusStatus::link_down;
    deliver_outputs = false;
  } else if (frames_to_drop_ > 0) {
    --frames_to_drop_;
    status = BusStatus::frame_lost;
    deliver_outputs = false;
  } else if (not_op_exchanges_ > 0) {
    --not_op_exchanges_;
    status = BusStatus::slave_not_op;
    delivered.drives[not_op_drive_] = DriveOutputs{};  // the slave's application gets the safe outputs
  } else if (short_wkc_exchanges_ > 0) {
    --short_wkc_exchanges_;
    status = BusStatus::working_counter_low;
  }
  if (status == BusStatus::ok) inputs = twin_.inputs();
  if (status == BusStatus::frame_lost || status == BusStatus::link_down) ++frames_lost_;
  if (deliver_outputs) {
    deliver(delivered);
  } else {
    // The drives keep their last references until the watchdog gives them the safe outputs.
    ++cycles_without_outputs_;
    if (watchdog_cycles_ > 0 && cycles_without_outputs_ > watchdog_cycles_) twin_.apply_outputs(ProcessOutputs{});
  }
  // Time passes whether or not the frame arrived.
  if (mode_ == StepMode::on_exchange) twin_.step();
  return status;
}

void SimBus::advance_virtual_time(double dt_s) {
  if (mode_ != StepMode::on_advance || !(dt_s > 0.0)) return;
  const double cycle = twin_.true_parameters().simulation.cycle_time_s;
  pending_time_s_ += dt_s;
  const double cycles = std::floor(pending_time_s_ / cycle + 1e-9);
  for (int k = 0; k < static_cast<int>(cycles); ++k) twin_.step();
  pending_time_s_ -= cycles * cycle;
  if (pending_time_s_ < 0.0) pending_time_s_ = 0.0;
}

}  // namespace rt::bus::sim
