#pragma once
/// @file
/// Stepped-sine excitation with adaptive amplitude, ramped amplitude changes, lock-in accumulation
/// and an abort envelope (paper section 5.1 / step VI).
///
/// Off the cycle: a `SteppedSinePlan` (plain data, SI units) is checked and compiled by
/// `compile_plan` into a fixed-size `SteppedSineSchedule` (coherent grid, sample counts). On the cycle:
/// `SteppedSine::step` is called once per control cycle with the measured positions and the
/// controller's current demands; it adds the excitation to the demand of the active input in place,
/// accumulates the lock-in of every channel and publishes each finished point. It allocates nothing,
/// takes no lock, makes no syscall and throws nothing.
///
/// ## Coherent grid
/// A requested frequency f_req becomes f = P/(N·T_s) with P = max(block_min_periods,
/// ⌈f_req·block_min_s⌉) whole periods in N = round(P/(f_req·T_s)) samples per lock-in block, so every
/// block spans whole periods exactly (|f − f_req|/f_req ≤ 1/(2N)).
///
/// ## Per point
///   ramp    amplitude moves linearly from the previous to the new amplitude over
///           max(ramp_periods/f, ramp_min_s) — never a jump; the phase runs on continuously
///   settle  max(settle_periods/f, settle_min_s) at constant amplitude (closed loop transients decay)
///   measure M = blocks × N samples into the lock-in bank
///   extend  while the relative standard deviation of the mean coefficient of the excited axis'
///           own sensor, √((1 − γ²)/(M·γ²)), exceeds max_relative_std, M doubles (up to max_blocks);
///           the sums carry on, nothing is thrown away
///   adapt   with Y = max over the four radial sensors (or the axial sensor for the axial input)
///           of |Y_c|: if Y is outside [target·(1−tol), target·(1+tol)] and fewer than
///           `max_adaptations` were made, A' = clip(A·target/Y, A/2 … 2A, min … max amplitude),
///           further capped so that A'/A·max_c |U_c| ≤ current_amplitude_limit_a and so that the
///           peaks scaled the same way (peak − |first harmonic| + |first harmonic|·A'/A) stay inside
///           the guard band below; ramp to A', settle, measure again. The next point starts from the
///           same rule applied to this point's result, its peaks allowed to grow kNextPointGrowth×.
///   guard   any cycle of ramp, settle or measure with |y_c| above envelope_guard·displacement_limit_m
///           or |u_c| above envelope_guard·current_limit_a halves the amplitude (ramped, as always),
///           then settles and measures afresh. A lightly damped mode can take the response far past
///           what the previous point's result predicts (the 600 Hz bending mode with ζ 0.007 does);
///           backing off (ramped over abort_ramp_s) keeps the run going where the abort envelope would end it. For one ramp +
///           settle after a back-off the mode's response is left to decay: only a response still
///           growing, half-way from the level that triggered to the envelope, backs off again. At the
///           minimum amplitude, or after kMaxBackoffs on one point, only the abort envelope remains.
/// Where the next amplitude had to be lowered for a grown response to stay inside the guard band,
/// the amplitude first ramps to half of it on the old frequency, the frequency switches there, and
/// the amplitude ramps up on the new frequency under the guard: the switch's transient (the old
/// response ringing out while the new one builds) starts from half the level. On the twin with the
/// rigid LQR the switch from 425 to 514 Hz at full amplitude took i_y_D from 5.0 to 8.0 A peak within
/// two periods. Elsewhere the frequency switches at once and the amplitude ramps on the new one.
/// Between inputs the amplitude ramps to zero on the old input before ramping up on the new one.
///
/// ## Abort envelope
/// Any cycle with |y_c| > displacement_limit_m on a sensor channel or |u_c| > current_limit_a on a
/// current demand (after the excitation is added) aborts: the amplitude ramps to zero over
/// abort_ramp_s, the rotor stays levitated under the controller, and every finished point is kept.
/// The supervisor still trips on anything worse.

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "rt/excite/envelope_guard.hpp"
#include "rt/excite/excitation_run.hpp"
#include "rt/excite/lock_in.hpp"
#include "rt/excite/plan_checks.hpp"

namespace rt::excite {

inline constexpr int kMaxPoints = 160;   ///< frequency points per input
inline constexpr int kMaxRecords = kMaxPoints * kInputCount;
/// Growth of the response from one frequency point to the next that the starting amplitude allows
/// for, inside the guard band (costs at most one more adaptation where the response does not grow).
inline constexpr double kNextPointGrowth = 2.0;

/// What the operator asks for (JSON-able by the server; SI units).
struct SteppedSinePlan {
  std::vector<ExcitationInput> inputs{ExcitationInput::x_d, ExcitationInput::y_d, ExcitationInput::x_nd,
                                      ExcitationInput::y_nd};
  double f_min_hz = 1.0;                 ///< log grid from f_min_hz …
  double f_max_hz = 750.0;               ///< … to f_max_hz
  int points = 36;                       ///< number of log-spaced points
  std::vector<double> extra_frequencies_hz;  ///< merged into the grid (e.g. a dense band at a mode)
  double target_displacement_m = 4e-6;   ///< adaptive amplitude: wanted first-harmonic |y|
  double target_tolerance = 0.5;         ///< accepted band target·(1 ± tol)
  int max_adaptations = 2;               ///< re-measurements per point for the amplitude
  double initial_amplitude_a = 0.05;     ///< first point of each input
  double min_amplitude_a = 0.005;
  double max_amplitude_a = 1.5;
  double current_amplitude_limit_a = 3.0;  ///< cap on the first-harmonic |u| of any current channel
  double ramp_periods = 1.0;
  double ramp_min_s = 0.005;
  double settle_periods = 3.0;
  double settle_min_s = 0.03;
  int block_min_periods = 1;
  double block_min_s = 0.02;
  int blocks = 3;                        ///< M lock-in blocks per point (coherence needs ≥ 2)
  double max_relative_std = 0.01;        ///< extend the measurement while the excited axis' sensor has a larger σ/|Y|
  int max_blocks = 48;                   ///< … up to this many blocks (doubling M each time)
  double max_measure_s = 0.5;            ///< … and only while the extended measurement stays this short
  double displacement_limit_m = 60e-6;   ///< abort envelope, per sensor channel
  double current_limit_a = 8.0;          ///< abort envelope, per current demand channel
  double envelope_guard = 0.8;           ///< back off above this fraction of the envelope (1 = never)
  double abort_ramp_s = 0.002;
};

/// One compiled frequency point.
struct PointTiming {
  double frequency_hz = 0.0;             ///< coherent f = P/(N·T_s)
  std::uint32_t periods_per_block = 0;   ///< P
  std::uint32_t samples_per_block = 0;   ///< N
  std::uint32_t ramp_samples = 0;
  std::uint32_t settle_samples = 0;
};

/// Fixed-size, realtime-usable form of a plan.
struct SteppedSineSchedule {
  double sample_time_s = 50e-6;
  int input_count = 0;
  std::array<ExcitationInput, kInputCount> inputs{};
  int point_count = 0;
  std::array<PointTiming, kMaxPoints> points{};
  double target_displacement_m = 0.0, target_tolerance = 0.0;
  int max_adaptations = 0;
  double initial_amplitude_a = 0.0, min_amplitude_a = 0.0, max_amplitude_a = 0.0;
  double current_amplitude_limit_a = 0.0;
  std::uint32_t blocks = 0;
  double max_relative_std = 0.0;
  std::uint32_t max_blocks = 0;
  double max_measure_s = 0.0;
  double displacement_limit_m = 0.0, current_limit_a = 0.0;
  double envelope_guard = 1.0;
  std::uint32_t abort_ramp_samples = 1;
  std::uint64_t nominal_samples = 0;     ///< length without adaptation repeats
  double nominal_duration_s() const { return static_cast<double>(nominal_samples) * sample_time_s; }
};

/// Checks every field (validate → coherent grid → schedule); throws PlanError on the first bad one.
SteppedSineSchedule compile_plan(const SteppedSinePlan& plan, double sample_time_s);

class SteppedSine {
 public:
  /// Loads a schedule and resets the results (off the cycle; only while not running).
  /// Returns false (and changes nothing) while running.
  bool load(const SteppedSineSchedule& schedule);
  /// Arms the run; the first `step` starts the first point.
  void start() noexcept;
  /// Requests a clean stop from any thread (ramps down, status aborted/requested).
  void request_abort() noexcept { abort_requested_.store(true, std::memory_order_relaxed); }

  /// One control cycle: adds the excitation to `signals.current_a[active input]` and accumulates.
  /// Returns the excitation added (A).
  double step(CycleSignals& signals) noexcept;

  // --- any thread ---
  RunStatus status() const noexcept { return status_.load(std::memory_order_acquire); }
  AbortReason abort_reason() const noexcept { return abort_reason_.load(std::memory_order_acquire); }
  /// Valid once status() is aborted (written before the status is published).
  const AbortSnapshot& abort_snapshot() const noexcept { return abort_at_; }
  /// Number of finished records; records [0, count) are immutable once published.
  std::uint32_t records_published() const noexcept { return published_.load(std::memory_order_acquire); }
  const PointRecord& record(std::uint32_t i) const noexcept { return records_[i]; }
  std::uint64_t samples_elapsed() const noexcept { return elapsed_.load(std::memory_order_relaxed); }
  const SteppedSineSchedule& schedule() const noexcept { return schedule_; }

 private:
  enum class Phase : std::uint8_t { ramp, settle, measure, ramp_down_point, ramp_down_input, stopping, done };
  // --- one cycle, in order: start, excitation, envelope, accumulate, then the phase's handler ---
  void begin_run() noexcept;
  /// Advances the amplitude ramp, adds the sine to the active input; returns the excitation (A).
  double excite(CycleSignals& signals, double sin_theta) noexcept;
  /// Abort envelope and guard; true while the cycle may be measured.
  bool watch_envelope(const CycleSignals& signals, CyclePeaks& peaks) noexcept;
  void accumulate(const CycleSignals& signals, double excitation_a, double cos_theta, double sin_theta,
                  const CyclePeaks& peaks) noexcept;
  void on_ramp(const PointTiming& point) noexcept;
  void on_settle(const PointTiming& point) noexcept;
  void on_measure(const PointTiming& point) noexcept;
  void on_ramp_down_point() noexcept;
  void on_ramp_down_input() noexcept;
  void on_stopping() noexcept;
  // --- transitions ---
  void begin_point(int point, double amplitude_a) noexcept;
  void begin_ramp(double to_amplitude_a, std::uint32_t samples) noexcept;
  void finish_measurement() noexcept;
  void publish(const LockInResult& result, bool in_band, bool limited) noexcept;
  /// `near_guard`: the next amplitude was lowered so that a grown response stays in the guard band.
  void advance_after_point(double next_amplitude_a, bool near_guard) noexcept;
  double adapted_amplitude(const LockInResult& r, double amplitude_a, bool& limited,
                           double response_growth = 1.0) const noexcept;
  /// First-harmonic |Y| (max over the excited axis' sensors) and |U| (current demands) of a result.
  void response_levels(const LockInResult& r, double& y, double& u) const noexcept;
  void stop(AbortReason reason) noexcept;
  void note_abort(const char* channel, double value, double limit) noexcept;
  void back_off(double envelope_used) noexcept;

  SteppedSineSchedule schedule_{};
  std::array<PointRecord, kMaxRecords> records_{};
  std::atomic<std::uint32_t> published_{0};
  std::atomic<RunStatus> status_{RunStatus::idle};
  std::atomic<AbortReason> abort_reason_{AbortReason::none};
  AbortSnapshot abort_at_{};
  std::atomic<bool> abort_requested_{false};
  std::atomic<std::uint64_t> elapsed_{0};
  bool armed_ = false;

  // cycle state
  Phase phase_ = Phase::done;
  int input_slot_ = 0;
  int point_ = 0;
  std::uint32_t n_ = 0;                 // sample index within the block period (mod N)
  double phase_offset_rad_ = 0.0;       // θ at n = 0 of the current point (phase-continuous switching)
  std::uint32_t phase_samples_left_ = 0;
  double amplitude_a_ = 0.0;            // current (possibly ramping) amplitude
  double ramp_from_a_ = 0.0, ramp_to_a_ = 0.0;
  std::uint32_t ramp_length_ = 1, ramp_pos_ = 0;
  double point_amplitude_a_ = 0.0;      // amplitude for this point's measurement
  double pending_amplitude_a_ = 0.0;    // the next point's, while ramping down before the switch
  std::uint8_t adaptations_ = 0;
  std::uint32_t target_blocks_ = 0;
  bool limited_ = false;
  double peak_y_ = 0.0, peak_u_ = 0.0;
  EnvelopeGuard guard_;
  LockInBank bank_;
};

}  // namespace rt::excite
