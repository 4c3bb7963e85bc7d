#include "rt/bus/ethercat/slave_segment.hpp"

#include <cstring>

namespace rt::bus::ethercat {

SlaveSegment::SlaveSegment(const EthercatConfig& config, Bus* backend) : backend_(backend) {
  slaves_.reserve(config.slaves.size());
  for (const SlaveConfig& s : config.slaves) {
    slaves_.push_back(std::make_unique<EmulatedEsc>(s, config.watchdog_ms * 1e-3));
  }
}

bool SlaveSegment::process(std::span<std::uint8_t> frame) {
  if (FrameParser::parse(frame, parsed_) != ParseError::ok) {
    ++frames_rejected_;
    return false;
  }
  bool process_data = false;
  for (std::size_t i = 0; i < parsed_.count; ++i) {
    Datagram& d = parsed_.datagrams[i];
    for (auto& slave : slaves_) slave->handle(d);
    d.circulated = false;
    process_data = process_data || d.command == Command::lrw || d.command == Command::lwr || d.command == Command::lrd;
  }
  ++frames_processed_;
  if (process_data) run_application();
  return true;
}

void SlaveSegment::advance_time(double dt_s) {
  for (auto& slave : slaves_) slave->advance_time(dt_s);
  // Backends that integrate on time rather than on exchange (DesignModelBus; SimBus in on_advance
  // mode) follow the same clock; for on-exchange backends this is a no-op.
  if (backend_ != nullptr) backend_->advance_virtual_time(dt_s);
}

void SlaveSegment::run_without_frame(double dt_s) {
  advance_time(dt_s);
  run_application();
}

void SlaveSegment::run_application() {
  for (auto& slave : slaves_) {
    const SlaveRole role = slave->config().role;
    if (!is_drive(role)) continue;
    DriveOutputs& out = outputs_.drives[drive_index(role)];
    if (slave->outputs_valid()) {
      std::memcpy(&out, slave->outputs(), sizeof out);
    } else {
      out = DriveOutputs{};  // safe state: disable voltage, zero current
    }
  }
  if (backend_ == nullptr) return;  // no application: input areas keep what tests put there
  backend_->exchange(outputs_, inputs_);
  for (auto& slave : slaves_) {
    const SlaveRole role = slave->config().role;
    if (is_drive(role)) {
      std::memcpy(slave->inputs(), &inputs_.drives[drive_index(role)], sizeof(DriveInputs));
    } else {
      std::memcpy(slave->inputs(), &inputs_.sensors, sizeof(SensorInputs));
    }
  }
  ++application_cycles_;
}

}  // namespace rt::bus::ethercat
