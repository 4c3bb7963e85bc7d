#include "rt/bus/ethercat/bench_rig.hpp"

#include <cmath>

namespace rt::bus::ethercat {

BenchRig::BenchRig(double cycle_s, double current_time_constant_s)
    : alpha_(1.0 - std::exp(-cycle_s / current_time_constant_s)) {}

void BenchRig::inject_drive_fault(DriveIndex drive, std::uint16_t error_code) {
  drives_[static_cast<std::size_t>(drive)].inject_fault(error_code);
}

BusStatus BenchRig::exchange(const ProcessOutputs& outputs, ProcessInputs& inputs) {
  for (std::size_t k = 0; k < kDriveCount; ++k) {
    cia402::Drive& drive = drives_[k];
    drive.apply(outputs.drives[k].controlword);
    const bool on = drive.power_enabled();
    const double ref_a = on ? outputs.drives[k].current_ref_a_ma : 0.0;
    const double ref_b = on ? outputs.drives[k].current_ref_b_ma : 0.0;
    current_a_ma_[k] += alpha_ * (ref_a - current_a_ma_[k]);
    current_b_ma_[k] += alpha_ * (ref_b - current_b_ma_[k]);
    DriveInputs& in = inputs.drives[k];
    in.statusword = drive.statusword();
    in.error_code = drive.error_code();
    in.current_a_ma = static_cast<std::int32_t>(std::lround(current_a_ma_[k]));
    in.current_b_ma = static_cast<std::int32_t>(std::lround(current_b_ma_[k]));
  }
  for (std::size_t c = 0; c < kPositionChannelCount; ++c) inputs.sensors.position_nm[c] = positions_nm_[c];
  inputs.sensors.encoder_counts = encoder_counts_;
  inputs.sensors.status = 0;
  ++cycles_;
  return BusStatus::ok;
}

}  // namespace rt::bus::ethercat
