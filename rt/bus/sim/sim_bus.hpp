#pragma once
/// @file
/// SimBus: the rt::bus::Bus over the digital twin.
///
/// Timing (latency_cycles() = 1 + extra_pipeline_cycles, default 1, like EtherCAT's pipelining):
/// exchange k returns the inputs latched at the end of the previous twin step (time t_k), then
/// hands `outputs` to the twin, which applies them over [t_k + P·T, …] (P = extra pipeline
/// cycles, default 0) — so outputs written in exchange k first show in the inputs of exchange k+1+P.
///
/// Stepping: in StepMode::on_exchange (virtual time, default) each exchange advances the twin by
/// one cycle after latching the outputs and `advance_virtual_time` is a no-op. In
/// StepMode::on_advance (driven by a wall clock) exchange only samples and latches;
/// `advance_virtual_time(dt)` advances the twin by round(dt / T) cycles, carrying the remainder.
///
/// Fault injection for tests, each what the EtherCAT segment does in the same fault: drop frames
/// (exchange returns frame_lost, inputs keep their last values and the outputs do not reach the
/// drives), a short working counter (the drives get the outputs, the inputs are not delivered), a
/// drive's slave out of OP (that drive gets the safe outputs: disable voltage, zero current), link
/// down, drive faults, an overcurrent, invalid sensors. Like the slaves' SM watchdog, drives that
/// have received no outputs for `output_watchdog_s` (100 ms, config/ethercat.json's watchdog_ms)
/// apply the safe outputs until outputs arrive again.
/// Real-time safe: no allocation, lock or blocking.

#include <array>
#include <cstdint>

#include "rt/bus/bus.hpp"
#include "rt/twin/digital_twin.hpp"

namespace rt::bus::sim {

enum class StepMode : std::uint8_t { on_exchange, on_advance };

class SimBus final : public Bus {
 public:
  static constexpr int kMaxExtraPipelineCycles = 4;

  /// Throws std::invalid_argument on bad twin parameters or extra_pipeline_cycles outside 0..4.
  explicit SimBus(const twin::RigSimParameters& parameters, StepMode mode = StepMode::on_exchange,
                  int extra_pipeline_cycles = 0);

  BusStatus exchange(const ProcessOutputs& outputs, ProcessInputs& inputs) override;
  void advance_virtual_time(double dt_s) override;
  int latency_cycles() const override { return 1 + extra_pipeline_cycles_; }
  /// on_exchange: one twin cycle per exchange; on_advance: the twin follows the time it is given.
  PlantTime plant_time() const override {
    return mode_ == StepMode::on_exchange ? PlantTime::per_exchange : PlantTime::continuous;
  }

  // --- fault injection -------------------------------------------------------------------------
  /// The next `frames` exchanges are lost.
  void drop_frames(int frames) { frames_to_drop_ = frames; }
  /// The next `exchanges` exchanges return working_counter_low (outputs delivered, inputs not).
  void short_working_counter(int exchanges) { short_wkc_exchanges_ = exchanges; }
  /// `drive`'s slave is out of OP for the next `exchanges` exchanges (slave_not_op): the drive gets
  /// the safe outputs, the inputs are not delivered.
  void slave_out_of_op(DriveIndex drive, int exchanges) {
    not_op_drive_ = static_cast<std::size_t>(drive);
    not_op_exchanges_ = exchanges;
  }
  void set_link_down(bool down) { link_down_ = down; }
  /// Time without delivered outputs after which the drives apply the safe outputs (≤ 0: never).
  void set_output_watchdog_s(double seconds);
  void inject_drive_fault(DriveIndex drive, std::uint16_t error_code) { twin_.inject_drive_fault(drive, error_code); }
  /// The drive's current control runs away until its own protection trips (DigitalTwin::inject_overcurrent).
  void inject_overcurrent(DriveIndex drive) { twin_.inject_overcurrent(drive); }
  void set_sensor_invalid_mask(std::uint16_t mask) { twin_.set_sensor_invalid_mask(mask); }

  /// The twin behind the bus (tests: true state, parameters, linearised FRF).
  twin::DigitalTwin& twin() { return twin_; }
  const twin::DigitalTwin& twin() const { return twin_; }
  std::uint64_t frames_lost() const { return frames_lost_; }

 private:
  void deliver(const ProcessOutputs& outputs);

  twin::DigitalTwin twin_;
  StepMode mode_;
  int extra_pipeline_cycles_;
  std::array<ProcessOutputs, kMaxExtraPipelineCycles + 1> pipeline_{};
  int pipeline_head_ = 0;
  int frames_to_drop_ = 0;
  int short_wkc_exchanges_ = 0;
  int not_op_exchanges_ = 0;
  std::size_t not_op_drive_ = 0;
  bool link_down_ = false;
  long watchdog_cycles_ = 0;
  long cycles_without_outputs_ = 0;
  std::uint64_t frames_lost_ = 0;
  double pending_time_s_ = 0.0;
};

}  // namespace rt::bus::sim
