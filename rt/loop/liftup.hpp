#pragma once
/// @file
/// Steps IV and V: a lift-up from the backup bearings with traces and metrics.
///
/// `run_liftup` drives a `RigLoop` on any Bus in virtual time: step IV on `DesignModelBus` (the design
/// model (10)+(11), not the twin's truth), step V on the rig's `SimBus` (the twin). `compute_liftup_metrics`
/// evaluates measured telemetry, so step V on the wall clock (server: `RigRuntime` telemetry) uses the
/// same numbers.
///
/// Metrics per end (D = 0, ND = 1), from the lift command on:
///   overshoot_m        max(0, max_t y(t))  — the rotor rises from −C_min to 0; anything above 0 is overshoot
///   settling_time_s    last time |(x, y) − r| > settle_band_m (0 if it never leaves the band after start…)
///   peak_current_a     max_t |i_dq,measured|
///   steady_rms_current_a √(mean |i_dq,measured|²) over the final steady_window_s
///   final_error_m      mean |(x, y)| over the final steady_window_s
/// Pass/fail compares each with `LiftupRequirements`; every failed requirement is listed by name.

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "rt/bus/bus.hpp"
#include "rt/control/gain_set.hpp"
#include "rt/loop/rig_loop.hpp"
#include "rt/loop/rig_runtime.hpp"

namespace rt::loop {

/// Requirements of a lift-up (documented defaults, docs/realtime.md).
struct LiftupRequirements {
  double max_overshoot_m = 100e-6;          ///< ISO 14839-2 zone A/B is 0.3·C_min = 90 µm; allow 100 µm during lift
  double settle_band_m = 10e-6;             ///< band for the settling time
  double max_settling_time_s = 0.3;         ///< from the lift command
  double max_peak_current_a = 10.0;         ///< the drive limit (+1 % for measurement noise)
  double max_steady_rms_current_a = 3.0;    ///< gravity needs ≈ 1.97 A per end
  double max_final_error_m = 5e-6;          ///< "within a few µm of the centre"
};

struct LiftupOptions {
  control::LiftProfile profile = control::LiftProfile::step;
  double ramp_time_s = 0.1;
  double duration_s = 0.8;                  ///< simulated time from the lift command
  double settle_before_s = 0.01;            ///< time landed before the command (drives idle)
  double steady_window_s = 0.2;             ///< final window for RMS current and final error
  int trace_decimation = 1;                 ///< keep every n-th sample in the traces
  /// Asked every kStopCheckCycles cycles; true stops the simulation (result.stopped, no metrics):
  /// how a job that runs it is cancelled or held to its time limit.
  std::function<bool()> stop_requested;
  static constexpr std::uint64_t kStopCheckCycles = 1000;
};

struct LiftupTraces {
  std::vector<double> time_s;                            ///< from the lift command
  std::array<std::vector<double>, 4> position_m;         ///< x_D, y_D, x_ND, y_ND (measured)
  std::array<std::array<std::vector<double>, 2>, 2> current_dq_a;  ///< [end][d|q] measured
  std::array<std::array<std::vector<double>, 2>, 2> current_ref_dq_a;  ///< [end][d|q] reference
  std::vector<std::uint8_t> state;
};

struct EndMetrics {
  double overshoot_m = 0.0;
  double settling_time_s = 0.0;
  double peak_current_a = 0.0;
  double steady_rms_current_a = 0.0;
  double final_error_m = 0.0;
};

struct LiftupResult {
  bool reached_levitation = false;           ///< sequencer got to `levitating`
  control::RigState final_state = control::RigState::landed;
  control::TripCause trip_cause = control::TripCause::none;
  std::array<EndMetrics, 2> ends{};
  bool pass = false;
  std::vector<std::string> failures;         ///< e.g. "D overshoot_m 1.2e-4 > 1e-4"
  LiftupTraces traces;
  double wall_time_s = 0.0;                  ///< CPU wall time of the simulation
  double simulated_time_s = 0.0;
  bool stopped = false;                      ///< options.stop_requested ended it early
};

/// Computes metrics and pass/fail from traces whose time axis starts at the lift command.
void compute_liftup_metrics(const LiftupTraces& traces, const LiftupOptions& options,
                            const LiftupRequirements& requirements, LiftupResult& result);

/// Runs a lift-up in virtual time on `bus` (fresh rotor on the backup bearings).
/// Returns failures for invalid gains (named by field) rather than throwing.
LiftupResult run_liftup(bus::Bus& bus, const LoopConfig& config, const control::RadialGainSet& radial,
                        const control::AxialPidGains& axial, const LiftupOptions& options = {},
                        const LiftupRequirements& requirements = {});

/// Step V on a running `RigRuntime` (wall clock or virtual): sends `lift`, drains the runtime's
/// telemetry on the calling thread for `options.duration_s` of loop time, computes the metrics from
/// the measured samples. The caller must be the runtime's only telemetry consumer meanwhile.
/// Refusals ("loop not running", "lift-up only from landed", ...) are returned as failures.
LiftupResult run_liftup_on_runtime(RigRuntime& runtime, const LiftupOptions& options = {},
                                   const LiftupRequirements& requirements = {});

}  // namespace rt::loop
