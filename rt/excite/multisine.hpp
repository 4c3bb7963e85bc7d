#pragma once
/// @file
/// The orthogonal multisine on the cycle: plays precomputed period tables on all four radial inputs
/// and records the samples that the analyser (rt/excite/multisine_analysis.hpp) turns into lines off
/// the cycle. The plan, its lines and blocks: rt/excite/multisine_plan.hpp.
///
/// Per cycle, for radial input i:
///     d_i = g · [(1 − α)·σ_i^from·T_i^from[n] + α·σ_i^to·T_i^to[n]],   n = table index (mod N)
/// g is the table scale (ramped: start 0 → 1, a guard back-off halves it, the stop ramps it to 0),
/// α cross-fades from one sign pattern or table bank to the next (a block switch passes through zero
/// instead of jumping), σ are the block's Hadamard signs and T the period tables of the active bank.
/// While measuring, the eight radial channels (positions, current demands as sent) are written
/// into a recording preallocated for the whole plan, and each finished measurement (shaping period
/// or block) is published with a release counter. After a shaping period the generator keeps
/// playing ("hold") until the analyser commits the next tables into the staging bank, then
/// cross-fades to them.
///
/// It allocates nothing, takes no lock, makes no syscall and throws nothing in `step` (test counts
/// operator new). `load`, `staging_table` and `commit_tables` are for the analyser's thread.

#include <array>
#include <atomic>
#include <cstdint>
#include <span>
#include <vector>

#include "rt/excite/envelope_guard.hpp"
#include "rt/excite/excitation_run.hpp"
#include "rt/excite/multisine_plan.hpp"

namespace rt::excite {

/// Recorded channels: x_D, y_D, x_ND, y_ND positions (m), then i_x_D … i_y_ND current demands (A).
inline constexpr int kRecordedChannels = 8;

/// One finished measurement: a shaping period (block < 0) or a block of whole periods.
struct MultisineMeasurement {
  int block = -1;                   ///< orthogonal block, −1 for a shaping period
  int shaping_index = -1;           ///< shaping period, −1 for a block
  std::uint32_t first_index = 0;    ///< table index n of the first recorded sample
  std::uint32_t periods = 0;        ///< whole periods recorded
  double scale = 0.0;               ///< table scale g during the recording
  int bank = 0;                     ///< table bank played
  std::uint8_t backoffs = 0;        ///< guard back-offs before the recording was accepted
  double peak_displacement_m = 0.0; ///< max |y_c| during the recording
  double peak_current_a = 0.0;      ///< max |u_c| during the recording
  std::uint64_t end_sample = 0;     ///< generator samples elapsed at its end
};

class Multisine {
 public:
  /// Takes the schedule, allocates two table banks (4 × N each, zero) and the recording. Returns
  /// false (and changes nothing) while running.
  bool load(const MultisineSchedule& schedule);
  /// The staging bank's table of radial input `input` (N samples), to be filled before start() or
  /// while the generator holds after a shaping period; published by `commit_tables`.
  std::span<double> staging_table(int input);
  /// The bank `staging_table` writes (the other one is played).
  int staging_bank() const noexcept { return 1 - committed_bank_.load(std::memory_order_acquire); }
  /// Makes the staging bank the one played next (before start: the first one).
  void commit_tables() noexcept;
  /// Arms the run; the first `step` ramps in the committed tables with block 0's signs.
  void start() noexcept;
  /// Requests a clean stop from any thread (ramps down, status aborted/requested).
  void request_abort() noexcept { abort_requested_.store(true, std::memory_order_relaxed); }

  /// One control cycle: adds the excitation to the four radial demands in place.
  void step(CycleSignals& signals) noexcept;

  // --- any thread ---
  RunStatus status() const noexcept { return status_.load(std::memory_order_acquire); }
  AbortReason abort_reason() const noexcept { return abort_reason_.load(std::memory_order_acquire); }
  /// Valid once status() is aborted.
  const AbortSnapshot& abort_snapshot() const noexcept { return abort_at_; }
  std::uint64_t samples_elapsed() const noexcept { return elapsed_.load(std::memory_order_relaxed); }
  const MultisineSchedule& schedule() const noexcept { return schedule_; }
  /// Finished measurements (shaping periods first, then blocks); [0, count) are immutable.
  std::uint32_t measurements_done() const noexcept { return measured_.load(std::memory_order_acquire); }
  const MultisineMeasurement& measurement(std::uint32_t i) const noexcept { return measurements_[i]; }
  /// The recorded samples of channel `channel` of finished measurement `i` (periods × N).
  std::span<const float> recorded(std::uint32_t i, int channel) const noexcept;
  /// The table of input `input` in bank `bank` (what a measurement played, for the analyser).
  std::span<const double> table(int bank, int input) const noexcept;
  /// True while the generator plays on after a shaping period, waiting for `commit_tables`.
  bool holding() const noexcept { return holding_.load(std::memory_order_acquire); }

 private:
  enum class Phase : std::uint8_t { ramp, settle, measure, hold, stopping, done };
  struct Pattern {
    int bank = 0;
    std::array<double, kRadialInputCount> sign{};
  };
  void begin_run() noexcept;
  void excite(CycleSignals& signals) noexcept;
  bool watch_envelope(const CycleSignals& signals, CyclePeaks& peaks) noexcept;
  void record(const CycleSignals& signals, const CyclePeaks& peaks) noexcept;
  void on_ramp() noexcept;
  void on_settle() noexcept;
  void on_hold() noexcept;
  void on_stopping() noexcept;
  void finish_measurement() noexcept;
  void begin_measurement(int index) noexcept;   // ramp (if any) → settle → measure
  void cross_fade_to(const Pattern& to) noexcept;
  void ramp_scale(double to, std::uint32_t samples) noexcept;
  void back_off(double envelope_used) noexcept;
  void stop(AbortReason reason) noexcept;
  void note_abort(const char* channel, double value, double limit) noexcept;
  Pattern pattern_of_block(int block, int bank) const noexcept;
  bool ramping() const noexcept { return scale_pos_ < scale_len_ || fade_pos_ < fade_len_; }
  std::size_t region_offset(int measurement) const noexcept;
  std::uint32_t region_periods(int measurement) const noexcept;

  MultisineSchedule schedule_{};
  std::vector<double> tables_;          // [bank][input][n]
  std::vector<float> recording_;        // [channel][sample]
  std::size_t recording_per_channel_ = 0;
  std::vector<MultisineMeasurement> measurements_;
  std::atomic<std::uint32_t> measured_{0};
  std::atomic<int> committed_bank_{0};  // bank to play next (written by the analyser)
  std::atomic<std::uint32_t> commits_{0};
  std::atomic<bool> holding_{false};
  std::atomic<RunStatus> status_{RunStatus::idle};
  std::atomic<AbortReason> abort_reason_{AbortReason::none};
  AbortSnapshot abort_at_{};
  std::atomic<bool> abort_requested_{false};
  std::atomic<std::uint64_t> elapsed_{0};
  bool armed_ = false;

  // cycle state
  Phase phase_ = Phase::done;
  int measurement_ = 0;                 // shaping periods, then blocks
  std::uint32_t n_ = 0;                 // table index
  Pattern from_{}, to_{};
  std::uint32_t fade_pos_ = 0, fade_len_ = 0;
  double scale_ = 0.0, scale_from_ = 0.0, scale_to_ = 0.0;
  std::uint32_t scale_pos_ = 0, scale_len_ = 0;
  std::uint32_t settle_left_ = 0;
  std::uint32_t commits_seen_ = 0;
  std::size_t recorded_ = 0;            // samples of the current measurement so far
  std::uint32_t first_index_ = 0;
  double peak_y_ = 0.0, peak_u_ = 0.0;
  EnvelopeGuard guard_;
};

}  // namespace rt::excite
