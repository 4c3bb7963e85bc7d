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
/// Fault injection for tests: drop frames (exchange returns frame_lost, inputs keep their last
/// values and the outputs do not reach the drives), link down, drive faults, invalid sensors.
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

  // --- fault injection -------------------------------------------------------------------------
  /// The next `frames` exchanges are lost.
  void drop_frames(int frames) { frames_to_drop_ = frames; }
  void set_link_down(bool down) { link_down_ = down; }
  void inject_drive_fault(DriveIndex drive, std::uint16_t error_code) { twin_.inject_drive_fault(drive, error_code); }
  void set_sensor_invalid_mask(std::uint16_t mask) { twin_.set_sensor_invalid_mask(mask); }

  /// The twin behind the bus (tests: true state, parameters, linearised FRF).
  twin::DigitalTwin& twin() { return twin_; }
  const twin::DigitalTwin& twin() const { return twin_; }
  std::uint64_t frames_lost() const { return frames_lost_; }

 private:
  twin::DigitalTwin twin_;
  StepMode mode_;
  int extra_pipeline_cycles_;
  std::array<ProcessOutputs, kMaxExtraPipelineCycles + 1> pipeline_{};
  int pipeline_head_ = 0;
  int frames_to_drop_ = 0;
  bool link_down_ = false;
  std::uint64_t frames_lost_ = 0;
  double pending_time_s_ = 0.0;
};

}  // namespace rt::bus::sim
