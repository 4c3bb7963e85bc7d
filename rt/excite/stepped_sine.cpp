#include "rt/excite/stepped_sine.hpp"

#include "rt/excite/plan_checks.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace rt::excite {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

bool is_radial(ExcitationInput in) { return in != ExcitationInput::axial; }

using plan::bad;
using plan::require_non_negative;
using plan::require_positive;
using plan::samples_for;

/// Every field of the plan on its own and against the others; names the first bad one.
void validate(const SteppedSinePlan& plan, double ts) {
  require_positive("sample_time_s", ts);
  if (plan.inputs.empty()) bad("inputs", 0, "at least one input is needed");
  if (plan.inputs.size() > static_cast<std::size_t>(kInputCount))
    bad("inputs", static_cast<double>(plan.inputs.size()), "at most 5 inputs");
  for (std::size_t i = 0; i < plan.inputs.size(); ++i) {
    const auto v = static_cast<int>(plan.inputs[i]);
    if (v < 0 || v >= kInputCount) bad("inputs", v, "unknown input");
    for (std::size_t j = 0; j < i; ++j)
      if (plan.inputs[j] == plan.inputs[i]) bad("inputs", v, "listed twice");
  }
  plan::check_band(plan.f_min_hz, plan.f_max_hz, plan.points, kMaxPoints, plan.extra_frequencies_hz, 0.25 / ts,
                   "must be <= f_s/4 (lock-in needs >= 4 samples/period)", "must be in (0, f_s/4]");
  require_positive("target_displacement_m", plan.target_displacement_m);
  if (!std::isfinite(plan.target_tolerance) || plan.target_tolerance <= 0.0 || plan.target_tolerance >= 1.0)
    bad("target_tolerance", plan.target_tolerance, "must be in (0, 1)");
  plan::require_int_range("max_adaptations", plan.max_adaptations, 0, 10, "must be 0..10");
  require_positive("min_amplitude_a", plan.min_amplitude_a);
  require_positive("max_amplitude_a", plan.max_amplitude_a);
  if (plan.max_amplitude_a < plan.min_amplitude_a) bad("max_amplitude_a", plan.max_amplitude_a, "must be >= min_amplitude_a");
  require_positive("initial_amplitude_a", plan.initial_amplitude_a);
  if (plan.initial_amplitude_a < plan.min_amplitude_a || plan.initial_amplitude_a > plan.max_amplitude_a)
    bad("initial_amplitude_a", plan.initial_amplitude_a, "must lie in [min_amplitude_a, max_amplitude_a]");
  require_positive("current_amplitude_limit_a", plan.current_amplitude_limit_a);
  require_non_negative("ramp_periods", plan.ramp_periods);
  require_non_negative("ramp_min_s", plan.ramp_min_s);
  require_non_negative("settle_periods", plan.settle_periods);
  require_non_negative("settle_min_s", plan.settle_min_s);
  plan::require_int_range("block_min_periods", plan.block_min_periods, 1, 1000, "must be 1..1000");
  require_non_negative("block_min_s", plan.block_min_s);
  plan::require_int_range("blocks", plan.blocks, 1, 64, "must be 1..64");
  if (plan.max_blocks < plan.blocks || plan.max_blocks > 1024) bad("max_blocks", plan.max_blocks, "must be blocks..1024");
  require_positive("max_relative_std", plan.max_relative_std);
  require_non_negative("max_measure_s", plan.max_measure_s);
  plan::check_envelope(plan.displacement_limit_m, plan.current_limit_a, plan.envelope_guard, plan.abort_ramp_s);
  if (plan.target_displacement_m * (1.0 + plan.target_tolerance) >= plan.displacement_limit_m)
    bad("target_displacement_m", plan.target_displacement_m, "target band must stay below displacement_limit_m");
  if (plan.target_displacement_m * (1.0 + plan.target_tolerance) >= plan.envelope_guard * plan.displacement_limit_m)
    bad("target_displacement_m", plan.target_displacement_m,
        "target band must stay below envelope_guard * displacement_limit_m (the guard would fight the adaptation)");
  if (plan.max_amplitude_a >= plan.current_limit_a) bad("max_amplitude_a", plan.max_amplitude_a, "must be < current_limit_a");
}

/// The requested frequencies on the coherent grid f = P/(N·T_s), one point per distinct bin.
void coherent_grid(const SteppedSinePlan& plan, double ts, SteppedSineSchedule& s) {
  const std::vector<double> requested =
      plan::requested_frequencies(plan.f_min_hz, plan.f_max_hz, plan.points, plan.extra_frequencies_hz);
  for (double f_req : requested) {
    PointTiming p;
    p.periods_per_block = static_cast<std::uint32_t>(
        std::max<double>(plan.block_min_periods, std::ceil(f_req * plan.block_min_s - 1e-9)));
    p.samples_per_block = static_cast<std::uint32_t>(std::llround(p.periods_per_block / (f_req * ts)));
    p.frequency_hz = p.periods_per_block / (p.samples_per_block * ts);
    if (s.point_count > 0) {
      const PointTiming& last = s.points[s.point_count - 1];
      if (std::abs(last.frequency_hz - p.frequency_hz) <= 1e-9 * p.frequency_hz) continue;  // same coherent bin
    }
    if (s.point_count >= kMaxPoints) bad("extra_frequencies_hz", static_cast<double>(requested.size()), "more than 160 points in all");
    p.ramp_samples = samples_for(std::max(plan.ramp_periods / p.frequency_hz, plan.ramp_min_s), ts);
    p.settle_samples = samples_for(std::max(plan.settle_periods / p.frequency_hz, plan.settle_min_s), ts);
    s.points[s.point_count++] = p;
  }
}

/// The rest of the schedule: inputs, adaptation, envelope, nominal length.
void schedule_run(const SteppedSinePlan& plan, double ts, SteppedSineSchedule& s) {
  s.sample_time_s = ts;
  s.input_count = static_cast<int>(plan.inputs.size());
  for (std::size_t i = 0; i < plan.inputs.size(); ++i) s.inputs[i] = plan.inputs[i];
  s.target_displacement_m = plan.target_displacement_m;
  s.target_tolerance = plan.target_tolerance;
  s.max_adaptations = plan.max_adaptations;
  s.initial_amplitude_a = plan.initial_amplitude_a;
  s.min_amplitude_a = plan.min_amplitude_a;
  s.max_amplitude_a = plan.max_amplitude_a;
  s.current_amplitude_limit_a = plan.current_amplitude_limit_a;
  s.blocks = static_cast<std::uint32_t>(plan.blocks);
  s.max_blocks = static_cast<std::uint32_t>(plan.max_blocks);
  s.max_relative_std = plan.max_relative_std;
  s.max_measure_s = plan.max_measure_s;
  s.displacement_limit_m = plan.displacement_limit_m;
  s.current_limit_a = plan.current_limit_a;
  s.envelope_guard = plan.envelope_guard;
  s.abort_ramp_samples = samples_for(plan.abort_ramp_s, ts);
  std::uint64_t per_input = 0;
  for (int k = 0; k < s.point_count; ++k) {
    const PointTiming& p = s.points[k];
    per_input += p.ramp_samples + p.settle_samples + static_cast<std::uint64_t>(s.blocks) * p.samples_per_block;
  }
  per_input += s.points[s.point_count - 1].ramp_samples;  // ramp to zero at the end of the input
  s.nominal_samples = per_input * static_cast<std::uint64_t>(s.input_count);
}

}  // namespace

SteppedSineSchedule compile_plan(const SteppedSinePlan& plan, double ts) {
  validate(plan, ts);
  SteppedSineSchedule s;
  coherent_grid(plan, ts, s);
  schedule_run(plan, ts, s);
  return s;
}

bool SteppedSine::load(const SteppedSineSchedule& schedule) {
  const RunStatus st = status();
  if (st == RunStatus::running || armed_) return false;
  schedule_ = schedule;
  published_.store(0, std::memory_order_release);
  elapsed_.store(0, std::memory_order_relaxed);
  abort_reason_.store(AbortReason::none, std::memory_order_release);
  abort_at_ = AbortSnapshot{};
  abort_requested_.store(false, std::memory_order_relaxed);
  status_.store(RunStatus::idle, std::memory_order_release);
  phase_ = Phase::done;
  guard_.configure({schedule.displacement_limit_m, schedule.current_limit_a, schedule.envelope_guard});
  return true;
}

void SteppedSine::start() noexcept {
  if (schedule_.point_count == 0 || schedule_.input_count == 0) return;
  armed_ = true;
}

void SteppedSine::begin_ramp(double to_amplitude_a, std::uint32_t samples) noexcept {
  ramp_from_a_ = amplitude_a_;
  ramp_to_a_ = to_amplitude_a;
  ramp_length_ = std::max<std::uint32_t>(1, samples);
  ramp_pos_ = 0;
}

void SteppedSine::begin_point(int point, double amplitude_a) noexcept {
  // Phase-continuous switch: the new sine starts where the old one is.
  const PointTiming& old = schedule_.points[point_];
  if (old.samples_per_block > 0)
    phase_offset_rad_ = std::fmod(phase_offset_rad_ + kTwoPi * static_cast<double>(old.periods_per_block) *
                                                          static_cast<double>(n_) / old.samples_per_block,
                                  kTwoPi);
  n_ = 0;
  point_ = point;
  adaptations_ = 0;
  guard_.reset();
  limited_ = false;
  point_amplitude_a_ = amplitude_a;
  phase_ = Phase::ramp;
  begin_ramp(amplitude_a, schedule_.points[point].ramp_samples);
}

void SteppedSine::note_abort(const char* channel, double value, double limit) noexcept {
  abort_at_.input = schedule_.inputs[input_slot_];
  abort_at_.point_index = static_cast<std::uint16_t>(point_);
  abort_at_.frequency_hz = schedule_.points[point_].frequency_hz;
  switch (phase_) {
    case Phase::ramp: abort_at_.phase = "ramp"; break;
    case Phase::settle: abort_at_.phase = "settle"; break;
    case Phase::measure: abort_at_.phase = "measure"; break;
    case Phase::ramp_down_point: abort_at_.phase = "ramp before the next frequency"; break;
    case Phase::ramp_down_input: abort_at_.phase = "ramp between inputs"; break;
    case Phase::stopping: abort_at_.phase = "stop"; break;
    case Phase::done: abort_at_.phase = "done"; break;
  }
  abort_at_.channel = channel;
  abort_at_.value = value;
  abort_at_.limit = limit;
  abort_at_.amplitude_a = amplitude_a_;
  abort_at_.sample = elapsed_.load(std::memory_order_relaxed);
}

void SteppedSine::stop(AbortReason reason) noexcept {
  if (reason != AbortReason::none) abort_reason_.store(reason, std::memory_order_release);
  const std::uint32_t len = reason == AbortReason::none ? schedule_.points[point_].ramp_samples : schedule_.abort_ramp_samples;
  phase_ = Phase::stopping;
  begin_ramp(0.0, len);
}

void SteppedSine::response_levels(const LockInResult& r, double& y, double& u) const noexcept {
  y = 0.0;
  u = 0.0;
  if (is_radial(schedule_.inputs[input_slot_])) {
    for (int c = ch_x_d; c <= ch_y_nd; ++c) y = std::max(y, std::abs(r.mean[c]));
    for (int c = ch_i_x_d; c <= ch_i_y_nd; ++c) u = std::max(u, std::abs(r.mean[c]));
  } else {
    y = std::abs(r.mean[ch_z]);
    u = std::abs(r.mean[ch_i_z]);
  }
}

double SteppedSine::adapted_amplitude(const LockInResult& r, double a, bool& limited,
                                      double response_growth) const noexcept {
  double y = 0.0, u = 0.0;
  response_levels(r, y, u);
  const double ratio = y > 0.0 ? std::clamp(schedule_.target_displacement_m / y, 0.5, 2.0) : 2.0;
  double next = a * ratio;
  limited = false;
  if (next > schedule_.max_amplitude_a) { next = schedule_.max_amplitude_a; limited = true; }
  if (next < schedule_.min_amplitude_a) { next = schedule_.min_amplitude_a; limited = true; }
  if (u > 0.0 && next / a * u > schedule_.current_amplitude_limit_a) {
    next = std::max(schedule_.min_amplitude_a, a * schedule_.current_amplitude_limit_a / u);
    limited = true;
  }
  // Peaks scale with the first harmonic, the rest (levitation current, noise) stays: keep the scaled
  // peaks inside the guard band, so that the adaptation itself never walks into a back-off. For the
  // next frequency the response may be up to `response_growth` times larger (a mode between them).
  const auto cap_peak = [&](double first_harmonic, double peak, double limit) {
    if (!(first_harmonic > 0.0)) return;
    const double rest = std::max(0.0, peak - first_harmonic);
    const double room = schedule_.envelope_guard * limit - rest;
    const double grown = response_growth * first_harmonic;
    if (rest + grown * next / a > schedule_.envelope_guard * limit) {
      next = std::max(schedule_.min_amplitude_a, room > 0.0 ? a * room / grown : 0.0);
      limited = true;
    }
  };
  cap_peak(u, peak_u_, schedule_.current_limit_a);
  cap_peak(y, peak_y_, schedule_.displacement_limit_m);
  return next;
}

void SteppedSine::finish_measurement() noexcept {
  const LockInResult r = bank_.result();
  bool limited = false;
  const double next = adapted_amplitude(r, point_amplitude_a_, limited);
  double y = 0.0, u = 0.0;
  response_levels(r, y, u);
  const double lo = schedule_.target_displacement_m * (1.0 - schedule_.target_tolerance);
  const double hi = schedule_.target_displacement_m * (1.0 + schedule_.target_tolerance);
  const bool in_band = y >= lo && y <= hi;
  const bool can_move = std::abs(next - point_amplitude_a_) > 1e-6 * point_amplitude_a_;
  if (!in_band && adaptations_ < schedule_.max_adaptations && can_move) {
    ++adaptations_;
    point_amplitude_a_ = next;
    limited_ = limited || guard_.backoffs() > 0;
    phase_ = Phase::ramp;
    begin_ramp(next, schedule_.points[point_].ramp_samples);
    return;
  }
  publish(r, in_band, limited);
  // The next frequency starts lower where this one came near the guard: a step of the grid towards a
  // mode can double the response faster than a back-off ramps down (the twin's x_ND at 514 Hz did).
  bool next_limited = false;
  const double cautious = adapted_amplitude(r, point_amplitude_a_, next_limited, kNextPointGrowth);
  advance_after_point(std::min(next, cautious), cautious < next * (1.0 - 1e-9));
}

void SteppedSine::publish(const LockInResult& r, bool in_band, bool limited) noexcept {
  const std::uint32_t idx = published_.load(std::memory_order_relaxed);
  if (idx >= static_cast<std::uint32_t>(kMaxRecords)) return;
  PointRecord& rec = records_[idx];
  rec.input = schedule_.inputs[input_slot_];
  rec.point_index = static_cast<std::uint16_t>(point_);
  rec.frequency_hz = schedule_.points[point_].frequency_hz;
  rec.amplitude_a = point_amplitude_a_;
  rec.adaptations = adaptations_;
  rec.backoffs = guard_.backoffs();
  rec.amplitude_limited = limited_ || (!in_band && limited);
  rec.peak_displacement_m = peak_y_;
  rec.peak_current_a = peak_u_;
  rec.end_sample = elapsed_.load(std::memory_order_relaxed);
  rec.lock_in = r;
  rec.experiment = static_cast<std::uint8_t>(rec.input);
  rec.excitation = {};
  if (is_radial(rec.input)) rec.excitation[static_cast<int>(rec.input)] = r.mean[ch_excitation];
  published_.store(idx + 1, std::memory_order_release);
}

void SteppedSine::back_off(double envelope_used) noexcept {
  limited_ = true;
  point_amplitude_a_ = std::max(schedule_.min_amplitude_a, 0.5 * amplitude_a_);
  phase_ = Phase::ramp;
  // As fast as an abort ramps (the response near a mode grows by the period): still a ramp, no jump.
  const PointTiming& pt = schedule_.points[point_];
  const std::uint32_t ramp = std::min(pt.ramp_samples, schedule_.abort_ramp_samples);
  begin_ramp(point_amplitude_a_, ramp);
  guard_.backed_off(envelope_used, ramp + pt.settle_samples);
}

void SteppedSine::advance_after_point(double next_amplitude_a, bool near_guard) noexcept {
  if (point_ + 1 < schedule_.point_count) {
    // Near the guard band, switch at half the amplitude and ramp up on the new frequency: the switch's
    // transient is halved and the guard sees the response grow during the ramp.
    if (near_guard) {
      phase_ = Phase::ramp_down_point;  // lower first, on this frequency; switch afterwards
      pending_amplitude_a_ = next_amplitude_a;
      begin_ramp(0.5 * std::min(next_amplitude_a, amplitude_a_), schedule_.points[point_].ramp_samples);
    } else {
      begin_point(point_ + 1, next_amplitude_a);
    }
  } else if (input_slot_ + 1 < schedule_.input_count) {
    phase_ = Phase::ramp_down_input;
    begin_ramp(0.0, schedule_.points[point_].ramp_samples);
  } else {
    stop(AbortReason::none);
  }
}

void SteppedSine::begin_run() noexcept {
  armed_ = false;
  input_slot_ = 0;
  point_ = 0;
  n_ = 0;
  phase_offset_rad_ = 0.0;
  amplitude_a_ = 0.0;
  status_.store(RunStatus::running, std::memory_order_release);
  begin_point(0, schedule_.initial_amplitude_a);
}

double SteppedSine::excite(CycleSignals& sig, double sin_theta) noexcept {
  // The amplitude holds while settling and measuring; every other phase ramps it.
  if (phase_ != Phase::settle && phase_ != Phase::measure && ramp_pos_ < ramp_length_) {
    ++ramp_pos_;
    amplitude_a_ = ramp_from_a_ + (ramp_to_a_ - ramp_from_a_) * static_cast<double>(ramp_pos_) / ramp_length_;
  }
  const double d = amplitude_a_ * sin_theta;
  sig.current_a[static_cast<int>(schedule_.inputs[input_slot_])] += d;
  return d;
}

bool SteppedSine::watch_envelope(const CycleSignals& sig, CyclePeaks& peaks) noexcept {
  const bool exciting = phase_ == Phase::ramp || phase_ == Phase::settle || phase_ == Phase::measure;
  const bool may_back_off = exciting && amplitude_a_ > schedule_.min_amplitude_a * (1.0 + 1e-9);
  switch (guard_.watch(sig, may_back_off, peaks)) {
    case EnvelopeVerdict::displacement_abort:
      note_abort(kPositionChannelName[peaks.displacement_channel], peaks.displacement_m, schedule_.displacement_limit_m);
      stop(AbortReason::displacement_envelope);
      return false;
    case EnvelopeVerdict::current_abort:
      note_abort(kCurrentChannelName[peaks.current_channel], peaks.current_a, schedule_.current_limit_a);
      stop(AbortReason::current_envelope);
      return false;
    case EnvelopeVerdict::back_off:
      back_off(peaks.envelope_used);
      return false;
    case EnvelopeVerdict::inside: break;
  }
  return true;
}

void SteppedSine::accumulate(const CycleSignals& sig, double d, double c, double s, const CyclePeaks& peaks) noexcept {
  ChannelSample x;
  for (int k = 0; k < 5; ++k) {
    x[ch_x_d + k] = sig.position_m[k];
    x[ch_i_x_d + k] = sig.current_a[k];
  }
  x[ch_excitation] = d;
  bank_.add(x, c, s);
  peak_y_ = std::max(peak_y_, peaks.displacement_m);
  peak_u_ = std::max(peak_u_, peaks.current_a);
}

void SteppedSine::on_ramp(const PointTiming& pt) noexcept {
  if (ramp_pos_ < ramp_length_) return;
  phase_ = Phase::settle;
  phase_samples_left_ = pt.settle_samples;
}

void SteppedSine::on_settle(const PointTiming& pt) noexcept {
  if (phase_samples_left_ > 1) {
    --phase_samples_left_;
    return;
  }
  phase_ = Phase::measure;
  bank_.reset(pt.samples_per_block);
  target_blocks_ = schedule_.blocks;
  peak_y_ = peak_u_ = 0.0;
}

void SteppedSine::on_measure(const PointTiming& pt) noexcept {
  if (bank_.blocks_done() < target_blocks_) return;
  // Extend while the excited axis' own sensor is still too noisy (the sums carry on).
  const LockInResult r = bank_.result();
  const int in = static_cast<int>(schedule_.inputs[input_slot_]);
  const double g2 = std::clamp(r.coherence[ch_x_d + in], 1e-12, 1.0);
  const double rel_std = std::sqrt((1.0 - g2) / (static_cast<double>(r.blocks) * g2));
  const double extended_s = 2.0 * target_blocks_ * pt.samples_per_block * schedule_.sample_time_s;
  if (rel_std > schedule_.max_relative_std && target_blocks_ < schedule_.max_blocks && extended_s <= schedule_.max_measure_s) {
    target_blocks_ = std::min(schedule_.max_blocks, 2 * target_blocks_);
    return;
  }
  finish_measurement();
}

void SteppedSine::on_ramp_down_point() noexcept {
  if (ramp_pos_ >= ramp_length_) begin_point(point_ + 1, pending_amplitude_a_);
}

void SteppedSine::on_ramp_down_input() noexcept {
  if (ramp_pos_ < ramp_length_) return;
  ++input_slot_;
  begin_point(0, schedule_.initial_amplitude_a);
}

void SteppedSine::on_stopping() noexcept {
  if (ramp_pos_ < ramp_length_) return;
  amplitude_a_ = 0.0;
  phase_ = Phase::done;
  status_.store(abort_reason() == AbortReason::none ? RunStatus::completed : RunStatus::aborted, std::memory_order_release);
}

double SteppedSine::step(CycleSignals& sig) noexcept {
  if (armed_) begin_run();
  if (phase_ == Phase::done) return 0.0;
  if (abort_requested_.load(std::memory_order_relaxed) && phase_ != Phase::stopping) {
    note_abort("", 0.0, 0.0);
    stop(AbortReason::requested);
  }

  const PointTiming& pt = schedule_.points[point_];
  const double theta = phase_offset_rad_ + kTwoPi * static_cast<double>(pt.periods_per_block) *
                                               static_cast<double>(n_) / pt.samples_per_block;
  const double s = std::sin(theta), c = std::cos(theta);
  const double d = excite(sig, s);
  if (phase_ != Phase::stopping) {
    CyclePeaks peaks;
    if (watch_envelope(sig, peaks) && phase_ == Phase::measure) accumulate(sig, d, c, s, peaks);
  }
  guard_.tick();
  if (++n_ >= pt.samples_per_block) n_ = 0;
  elapsed_.fetch_add(1, std::memory_order_relaxed);

  switch (phase_) {
    case Phase::ramp: on_ramp(pt); break;
    case Phase::settle: on_settle(pt); break;
    case Phase::measure: on_measure(pt); break;
    case Phase::ramp_down_point: on_ramp_down_point(); break;
    case Phase::ramp_down_input: on_ramp_down_input(); break;
    case Phase::stopping: on_stopping(); break;
    case Phase::done: break;
  }
  return d;
}

}  // namespace rt::excite
