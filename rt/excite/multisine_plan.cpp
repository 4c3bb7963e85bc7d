#include "rt/excite/multisine_plan.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <string>

#include "rt/excite/plan_checks.hpp"

namespace rt::excite {

namespace {

using plan::bad;
using plan::require_non_negative;
using plan::require_positive;
using plan::samples_for;

constexpr int kMaxGridPoints = 160;

void validate(const MultisinePlan& p, double ts) {
  require_positive("sample_time_s", ts);
  plan::check_band(p.f_min_hz, p.f_max_hz, p.points, kMaxGridPoints, p.extra_frequencies_hz, 0.25 / ts,
                   "must be <= f_s/4 (>= 4 samples per period of the highest line)", "must be in (0, f_s/4]");
  require_positive("period_s", p.period_s);
  if (p.period_s > 20.0) bad("period_s", p.period_s, "must be <= 20 s");
  if (std::llround(p.period_s / ts) < 8) bad("period_s", p.period_s, "must hold at least 8 samples");
  double lowest = p.f_min_hz;
  for (double f : p.extra_frequencies_hz) lowest = std::min(lowest, f);
  if (p.period_s * lowest < 1.0 - 1e-9)
    bad("period_s", p.period_s, "the line spacing 1/period_s must not exceed the lowest requested frequency");
  plan::require_int_range("periods", p.periods, 2, 64, "must be 2..64 (the noise variance needs two periods)");
  if (p.orthogonal_blocks != 4 && p.orthogonal_blocks != 8 && p.orthogonal_blocks != 16)
    bad("orthogonal_blocks", p.orthogonal_blocks, "must be 4, 8 or 16 (orthogonal sign patterns of four inputs)");
  plan::require_int_range("shaping_periods", p.shaping_periods, 0, 5, "must be 0..5");
  const double recorded = static_cast<double>(p.orthogonal_blocks) * p.periods * std::llround(p.period_s / ts);
  if (recorded > static_cast<double>(kMaxMultisineRecordedSamples))
    bad("periods", p.periods, "orthogonal_blocks x periods x period_s / T_s must stay <= 2400000 recorded samples");
  plan::check_envelope(p.displacement_limit_m, p.current_limit_a, p.envelope_guard, p.abort_ramp_s);
  require_positive("target_displacement_m", p.target_displacement_m);
  if (p.target_displacement_m >= p.envelope_guard * p.displacement_limit_m)
    bad("target_displacement_m", p.target_displacement_m, "must stay below envelope_guard * displacement_limit_m");
  require_positive("min_amplitude_a", p.min_amplitude_a);
  require_positive("max_amplitude_a", p.max_amplitude_a);
  if (p.max_amplitude_a < p.min_amplitude_a) bad("max_amplitude_a", p.max_amplitude_a, "must be >= min_amplitude_a");
  if (p.max_amplitude_a >= p.current_limit_a) bad("max_amplitude_a", p.max_amplitude_a, "must be < current_limit_a");
  require_positive("initial_amplitude_a", p.initial_amplitude_a);
  if (p.initial_amplitude_a < p.min_amplitude_a || p.initial_amplitude_a > p.max_amplitude_a)
    bad("initial_amplitude_a", p.initial_amplitude_a, "must lie in [min_amplitude_a, max_amplitude_a]");
  require_positive("current_amplitude_limit_a", p.current_amplitude_limit_a);
  if (!std::isfinite(p.peak_fraction) || p.peak_fraction <= 0.0 || p.peak_fraction > p.envelope_guard)
    bad("peak_fraction", p.peak_fraction, "must be in (0, envelope_guard]");
  require_non_negative("ramp_s", p.ramp_s);
  require_non_negative("settle_s", p.settle_s);
}

/// Requested frequencies → the nearest odd harmonics of f₀, merged where they coincide.
void excited_lines(const MultisinePlan& p, MultisineSchedule& s) {
  const double f0 = s.line_spacing_hz();
  for (double f : plan::requested_frequencies(p.f_min_hz, p.f_max_hz, p.points, p.extra_frequencies_hz)) {
    // nearest odd harmonic, a tie (an even harmonic requested) to the lower one
    const long pairs = std::max(0L, static_cast<long>(std::floor((f / f0 - 1.0) / 2.0 + 0.5 - 1e-9)));
    const auto k = static_cast<std::uint32_t>(2 * pairs + 1);
    if (s.excited.empty() || s.excited.back() != k) s.excited.push_back(k);
  }
  if (s.excited.size() > static_cast<std::size_t>(kMaxMultisineLines))
    bad("points", static_cast<double>(s.excited.size()), "more than 400 excited lines in all");
  if (2.0 * s.excited.back() >= s.period_samples) bad("f_max_hz", p.f_max_hz, "the highest line must lie below f_s/2");
  for (std::uint32_t k = s.excited.front() + 1, i = 1; k < s.excited.back(); ++k) {
    if (k == s.excited[i]) {
      ++i;
      continue;
    }
    (k % 2 ? s.detection_odd : s.detection_even).push_back(k);
  }
}

void schedule_run(const MultisinePlan& p, double ts, MultisineSchedule& s) {
  s.periods = p.periods;
  s.blocks = p.orthogonal_blocks;
  s.shaping_periods = p.shaping_periods;
  s.target_displacement_m = p.target_displacement_m;
  s.initial_amplitude_a = p.initial_amplitude_a;
  s.min_amplitude_a = p.min_amplitude_a;
  s.max_amplitude_a = p.max_amplitude_a;
  s.current_amplitude_limit_a = p.current_amplitude_limit_a;
  s.peak_fraction = p.peak_fraction;
  s.ramp_samples = samples_for(p.ramp_s, ts);
  s.settle_samples = samples_for(p.settle_s, ts);
  s.abort_ramp_samples = samples_for(p.abort_ramp_s, ts);
  s.phase_seed = p.phase_seed;
  s.envelope = {p.displacement_limit_m, p.current_limit_a, p.envelope_guard};
  const std::uint64_t lead = s.ramp_samples + s.settle_samples;
  s.nominal_samples = static_cast<std::uint64_t>(s.shaping_periods) * (lead + s.period_samples) +
                      static_cast<std::uint64_t>(s.blocks) * (lead + static_cast<std::uint64_t>(s.periods) * s.period_samples) +
                      s.ramp_samples;
}

}  // namespace

int block_sign(int input, int block) { return std::popcount(static_cast<unsigned>(input & block)) % 2 ? -1 : 1; }

MultisineSchedule compile_multisine_plan(const MultisinePlan& plan, double ts) {
  validate(plan, ts);
  MultisineSchedule s;
  s.sample_time_s = ts;
  s.period_samples = static_cast<std::uint32_t>(std::llround(plan.period_s / ts));
  excited_lines(plan, s);
  schedule_run(plan, ts, s);
  return s;
}

}  // namespace rt::excite
