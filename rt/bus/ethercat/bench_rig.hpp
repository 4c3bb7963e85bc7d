#pragma once
/// @file
/// The simplest rig the emulated slaves can stand for: five CiA 402 current drives on a test bench
/// with the rotor resting on its backup bearings. Each drive's current follows its reference with a
/// first-order lag (time constant `current_time_constant_s`) while "operation enabled" and decays to
/// zero otherwise; the sensor terminal reports fixed positions. It is the default backend behind the
/// emulated slaves when the digital twin (rt/bus/sim SimBus) is not used; any rt::bus::Bus can take
/// its place. One `exchange` = one cycle of `cycle_s`.

#include <array>

#include "rt/bus/bus.hpp"
#include "rt/bus/ethercat/cia402.hpp"

namespace rt::bus::ethercat {

class BenchRig final : public Bus {
 public:
  explicit BenchRig(double cycle_s = 50e-6, double current_time_constant_s = 0.5e-3);

  BusStatus exchange(const ProcessOutputs& outputs, ProcessInputs& inputs) override;
  int latency_cycles() const override { return 1; }

  /// Positions reported by the sensor terminal (default: rotor on the lower backup bearing).
  void set_positions_nm(const std::array<std::int32_t, kPositionChannelCount>& positions) { positions_nm_ = positions; }
  /// A drive fault: the drive goes to FAULT with `error_code` until a fault reset.
  void inject_drive_fault(DriveIndex drive, std::uint16_t error_code);
  const cia402::Drive& drive(DriveIndex d) const { return drives_[static_cast<std::size_t>(d)]; }
  std::uint64_t cycles() const { return cycles_; }

 private:
  double alpha_;  // 1 - exp(-cycle / tau)
  std::array<cia402::Drive, kDriveCount> drives_{};
  std::array<double, kDriveCount> current_a_ma_{};
  std::array<double, kDriveCount> current_b_ma_{};
  std::array<std::int32_t, kPositionChannelCount> positions_nm_{0, -250000, 0, -250000, 0};
  std::uint32_t encoder_counts_ = 0;
  std::uint64_t cycles_ = 0;
};

}  // namespace rt::bus::ethercat
