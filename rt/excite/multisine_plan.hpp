#pragma once
/// @file
/// The orthogonal multisine: what the operator asks for (`MultisinePlan`, JSON-able, SI units) and
/// its compiled form (`MultisineSchedule`), checked off the cycle by `compile_multisine_plan`.
///
/// ## Lines
/// One period of the excitation lasts N = round(period_s/T_s) samples; its lines are the harmonics
/// k·f₀ of f₀ = 1/(N·T_s). Only **odd** harmonics are excited: every requested frequency (the log
/// grid f_min_hz…f_max_hz with `points` points, plus `extra_frequencies_hz`, as for the stepped sine)
/// goes to the nearest odd harmonic, and frequencies that land on the same harmonic merge (below
/// about 5·f₀ the log grid is denser than the odd lines). Every other line between the lowest and
/// the highest excited one stays unexcited: the even lines show even-order nonlinear distortion,
/// the unexcited odd lines odd-order distortion (the best linear approximation's detection lines,
/// Pintelon & Schoukens).
///
/// ## Orthogonal blocks
/// All four radial inputs are excited at once, each with its own crest-factor-minimised phases.
/// In block b input i plays its period table times the sign H[i][b] of a Sylvester–Hadamard matrix
/// of order `orthogonal_blocks` (4, 8 or 16; rows 0–3). The sign patterns are orthogonal, so at every excited
/// line the blocks' first-harmonic vectors give G = Y·U⁻¹ (Y, U: 4 × blocks; least squares for
/// more than 4 blocks) — the same indirect closed-loop estimate as the stepped sine's four
/// experiments (rt/ident/frf.hpp).
///
/// ## Time line
///   shaping   `shaping_periods` single periods with all inputs in block 0's pattern: after each,
///             the analyser (off the cycle) sets each line's amplitude so that |y| (largest over the
///             sensors) comes near target_displacement_m, capped per line by max_amplitude_a and
///             current_amplitude_limit_a, and scales the whole spectrum so that the measured peaks,
///             grown with the new spectrum, stay below peak_fraction × either envelope
///   blocks    per block: ramp (cross-fade from the previous signs/table over ramp_s), settle for
///             settle_s, then `periods` whole periods recorded for the DFT off the cycle
/// The envelope guard and the abort envelope watch every cycle (rt/excite/envelope_guard.hpp): a
/// back-off halves the table scale (ramped) and measures the block (or shaping period) afresh.

#include <cstdint>
#include <vector>

#include "rt/excite/envelope_guard.hpp"
#include "rt/excite/plan_checks.hpp"

namespace rt::excite {

inline constexpr int kMaxMultisineLines = 400;      ///< excited lines
inline constexpr int kMaxMultisineBlocks = 16;
/// Samples recorded for the DFT (blocks × periods × N): 8 float channels, ≤ 77 MB.
inline constexpr std::uint64_t kMaxMultisineRecordedSamples = 2'400'000;

struct MultisinePlan {
  double f_min_hz = 1.0;                 ///< log grid from f_min_hz …
  double f_max_hz = 750.0;               ///< … to f_max_hz
  int points = 36;                       ///< number of log-spaced points
  std::vector<double> extra_frequencies_hz;  ///< merged into the grid (e.g. a dense band at a mode)
  double period_s = 1.0;                 ///< excitation period: lines on odd multiples of 1/period_s
  int periods = 4;                       ///< P whole periods recorded per block (≥ 2: the noise variance needs a spread)
  int orthogonal_blocks = 4;             ///< orthogonal blocks: 4, 8 or 16
  int shaping_periods = 2;               ///< single periods measured to shape the amplitude spectrum (0 = flat)
  double target_displacement_m = 1e-6;   ///< wanted first-harmonic |y| per line (largest over the sensors)
  double initial_amplitude_a = 0.02;     ///< per line, flat, before shaping
  double min_amplitude_a = 1e-3;         ///< per line
  double max_amplitude_a = 1.0;          ///< per line
  double current_amplitude_limit_a = 1.0;  ///< cap on the first-harmonic |u| of any current channel per line
  double peak_fraction = 0.6;            ///< shaping aims the peaks at this fraction of either envelope
  double ramp_s = 0.01;                  ///< cross-fade at a block switch or new tables
  double settle_s = 0.2;                 ///< after each ramp before recording (closed-loop transients decay)
  std::uint64_t phase_seed = 1;          ///< seed of the random starting phases of the crest-factor search
  double displacement_limit_m = 60e-6;   ///< abort envelope, per sensor channel
  double current_limit_a = 8.0;          ///< abort envelope, per current demand channel
  double envelope_guard = 0.8;           ///< back off above this fraction of the envelope (1 = never)
  double abort_ramp_s = 0.002;
};

/// The compiled plan (off the cycle; the generator copies what it needs when it loads).
struct MultisineSchedule {
  double sample_time_s = 50e-6;
  std::uint32_t period_samples = 0;      ///< N
  std::vector<std::uint32_t> excited;    ///< odd harmonic numbers k, ascending (line k at k·f₀)
  std::vector<std::uint32_t> detection_odd;   ///< unexcited odd harmonics between the first and last excited
  std::vector<std::uint32_t> detection_even;  ///< even harmonics between the first and last excited
  int periods = 0, blocks = 0, shaping_periods = 0;
  double target_displacement_m = 0.0;
  double initial_amplitude_a = 0.0, min_amplitude_a = 0.0, max_amplitude_a = 0.0;
  double current_amplitude_limit_a = 0.0;
  double peak_fraction = 0.0;
  std::uint32_t ramp_samples = 1, settle_samples = 1, abort_ramp_samples = 1;
  std::uint64_t phase_seed = 1;
  EnvelopeLimits envelope;
  std::uint64_t nominal_samples = 0;     ///< length without back-offs or waits for the analyser
  double line_spacing_hz() const { return 1.0 / (period_samples * sample_time_s); }
  double frequency_hz(std::uint32_t harmonic) const { return harmonic * line_spacing_hz(); }
  double nominal_duration_s() const { return static_cast<double>(nominal_samples) * sample_time_s; }
  int line_count() const { return static_cast<int>(excited.size()); }
  int records_planned() const { return line_count() * blocks; }
};

/// Checks every field (validate → lines → schedule); throws PlanError on the first bad one.
MultisineSchedule compile_multisine_plan(const MultisinePlan& plan, double sample_time_s);

/// +1/−1: the sign of radial input `input` (0–3) in block `block` (row `input` of the Sylvester–Hadamard
/// matrix of order 16, whose leading 4×4, 4×8 and 4×16 parts have orthogonal rows).
int block_sign(int input, int block);

}  // namespace rt::excite
