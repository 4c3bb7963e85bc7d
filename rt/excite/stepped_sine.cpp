#include "rt/excite/stepped_sine.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace rt::excite {

namespace {
constexpr const char* kPositionChannel[kInputCount] = {"x_D", "y_D", "x_ND", "y_ND", "z"};
constexpr const char* kCurrentChannel[kInputCount] = {"i_x_D", "i_y_D", "i_x_ND", "i_y_ND", "i_z"};
}  // namespace

const char* to_string(ExcitationInput input) {
  const auto i = static_cast<int>(input);
  return i < kInputCount ? kPositionChannel[i] : "unknown";
}

std::optional<ExcitationInput> input_from_name(std::string_view name) {
  for (int i = 0; i < kInputCount; ++i)
    if (name == kPositionChannel[i]) return static_cast<ExcitationInput>(i);
  return std::nullopt;
}

const char* to_string(RunStatus status) {
  switch (status) {
    case RunStatus::idle: return "idle";
    case RunStatus::running: return "running";
    case RunStatus::completed: return "completed";
    case RunStatus::aborted: return "aborted";
  }
  return "unknown";
}

const char* to_string(AbortReason reason) {
  switch (reason) {
    case AbortReason::none: return "none";
    case AbortReason::displacement_envelope: return "displacement envelope left";
    case AbortReason::current_envelope: return "current envelope left";
    case AbortReason::requested: return "abort requested";
  }
  return "unknown";
}

PlanError::PlanError(std::string field, double value, const std::string& what)
    : std::invalid_argument(what), field_(std::move(field)), value_(value) {}

namespace {

[[noreturn]] void bad(const char* field, double value, const char* reason) {
  std::ostringstream os;
  os << field << " = " << value << ": " << reason;
  throw PlanError(field, value, os.str());
}

void require_positive(const char* field, double v) {
  if (!std::isfinite(v) || v <= 0.0) bad(field, v, "must be finite and > 0");
}
void require_non_negative(const char* field, double v) {
  if (!std::isfinite(v) || v < 0.0) bad(field, v, "must be finite and >= 0");
}

std::uint32_t samples_for(double seconds, double sample_time_s) {
  return static_cast<std::uint32_t>(std::max(1.0, std::ceil(seconds / sample_time_s - 1e-9)));
}

constexpr double kTwoPi = 2.0 * std::numbers::pi;

bool is_radial(ExcitationInput in) { return in != ExcitationInput::axial; }

}  // namespace

std::string describe(const AbortSnapshot& at, AbortReason reason) {
  std::ostringstream os;
  os.precision(3);
  if (reason == AbortReason::displacement_envelope)
    os << at.channel << ' ' << at.value * 1e6 << " um > " << at.limit * 1e6 << " um";
  else if (reason == AbortReason::current_envelope)
    os << at.channel << ' ' << at.value << " A > " << at.limit << " A";
  else
    os << to_string(reason);
  os << " at " << to_string(at.input) << ' ' << std::fixed << std::setprecision(1) << at.frequency_hz << " Hz (point "
     << at.point_index + 1 << ") during " << at.phase << ", excitation " << std::setprecision(3) << at.amplitude_a << " A";
  return os.str();
}

SteppedSineSchedule compile_plan(const SteppedSinePlan& plan, double ts) {
  require_positive("sample_time_s", ts);
  const double nyquist = 0.5 / ts;
  if (plan.inputs.empty()) bad("inputs", 0, "at least one input is needed");
  if (plan.inputs.size() > static_cast<std::size_t>(kInputCount))
    bad("inputs", static_cast<double>(plan.inputs.size()), "at most 5 inputs");
  for (std::size_t i = 0; i < plan.inputs.size(); ++i) {
    const auto v = static_cast<int>(plan.inputs[i]);
    if (v < 0 || v >= kInputCount) bad("inputs", v, "unknown input");
    for (std::size_t j = 0; j < i; ++j)
      if (plan.inputs[j] == plan.inputs[i]) bad("inputs", v, "listed twice");
  }
  require_positive("f_min_hz", plan.f_min_hz);
  require_positive("f_max_hz", plan.f_max_hz);
  if (plan.f_max_hz < plan.f_min_hz) bad("f_max_hz", plan.f_max_hz, "must be >= f_min_hz");
  if (plan.f_max_hz > 0.25 / ts) bad("f_max_hz", plan.f_max_hz, "must be <= f_s/4 (lock-in needs >= 4 samples/period)");
  if (plan.points < 1 || plan.points > kMaxPoints) bad("points", plan.points, "must be 1..160");
  if (plan.points == 1 && plan.f_max_hz != plan.f_min_hz) bad("points", plan.points, "one point needs f_min_hz == f_max_hz");
  for (double f : plan.extra_frequencies_hz)
    if (!std::isfinite(f) || f <= 0.0 || f > 0.25 / ts) bad("extra_frequencies_hz", f, "must be in (0, f_s/4]");
  require_positive("target_displacement_m", plan.target_displacement_m);
  if (!std::isfinite(plan.target_tolerance) || plan.target_tolerance <= 0.0 || plan.target_tolerance >= 1.0)
    bad("target_tolerance", plan.target_tolerance, "must be in (0, 1)");
  if (plan.max_adaptations < 0 || plan.max_adaptations > 10) bad("max_adaptations", plan.max_adaptations, "must be 0..10");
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
  if (plan.block_min_periods < 1 || plan.block_min_periods > 1000)
    bad("block_min_periods", plan.block_min_periods, "must be 1..1000");
  require_non_negative("block_min_s", plan.block_min_s);
  if (plan.blocks < 1 || plan.blocks > 64) bad("blocks", plan.blocks, "must be 1..64");
  if (plan.max_blocks < plan.blocks || plan.max_blocks > 1024) bad("max_blocks", plan.max_blocks, "must be blocks..1024");
  require_positive("max_relative_std", plan.max_relative_std);
  require_non_negative("max_measure_s", plan.max_measure_s);
  require_positive("displacement_limit_m", plan.displacement_limit_m);
  if (plan.target_displacement_m * (1.0 + plan.target_tolerance) >= plan.displacement_limit_m)
    bad("target_displacement_m", plan.target_displacement_m, "target band must stay below displacement_limit_m");
  require_positive("current_limit_a", plan.current_limit_a);
  if (!std::isfinite(plan.envelope_guard) || plan.envelope_guard < 0.1 || plan.envelope_guard > 1.0)
    bad("envelope_guard", plan.envelope_guard, "must be in [0.1, 1]");
  if (plan.target_displacement_m * (1.0 + plan.target_tolerance) >= plan.envelope_guard * plan.displacement_limit_m)
    bad("target_displacement_m", plan.target_displacement_m,
        "target band must stay below envelope_guard * displacement_limit_m (the guard would fight the adaptation)");
  if (plan.max_amplitude_a >= plan.current_limit_a) bad("max_amplitude_a", plan.max_amplitude_a, "must be < current_limit_a");
  require_positive("abort_ramp_s", plan.abort_ramp_s);

  std::vector<double> requested;
  for (int k = 0; k < plan.points; ++k) {
    const double t = plan.points == 1 ? 0.0 : static_cast<double>(k) / (plan.points - 1);
    requested.push_back(plan.f_min_hz * std::pow(plan.f_max_hz / plan.f_min_hz, t));
  }
  requested.insert(requested.end(), plan.extra_frequencies_hz.begin(), plan.extra_frequencies_hz.end());
  std::sort(requested.begin(), requested.end());

  SteppedSineSchedule s;
  s.sample_time_s = ts;
  s.input_count = static_cast<int>(plan.inputs.size());
  for (std::size_t i = 0; i < plan.inputs.size(); ++i) s.inputs[i] = plan.inputs[i];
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
  (void)nyquist;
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
  backoffs_ = 0;
  guard_rest_samples_ = 0;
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

double SteppedSine::adapted_amplitude(const LockInResult& r, double a, bool& limited,
                                      double response_growth) const noexcept {
  const bool radial = is_radial(schedule_.inputs[input_slot_]);
  double y = 0.0, u = 0.0;
  if (radial) {
    for (int c = ch_x_d; c <= ch_y_nd; ++c) y = std::max(y, std::abs(r.mean[c]));
    for (int c = ch_i_x_d; c <= ch_i_y_nd; ++c) u = std::max(u, std::abs(r.mean[c]));
  } else {
    y = std::abs(r.mean[ch_z]);
    u = std::abs(r.mean[ch_i_z]);
  }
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
  double y = 0.0;
  if (is_radial(schedule_.inputs[input_slot_])) {
    for (int c = ch_x_d; c <= ch_y_nd; ++c) y = std::max(y, std::abs(r.mean[c]));
  } else {
    y = std::abs(r.mean[ch_z]);
  }
  const double lo = schedule_.target_displacement_m * (1.0 - schedule_.target_tolerance);
  const double hi = schedule_.target_displacement_m * (1.0 + schedule_.target_tolerance);
  const bool in_band = y >= lo && y <= hi;
  const bool can_move = std::abs(next - point_amplitude_a_) > 1e-6 * point_amplitude_a_;
  if (!in_band && adaptations_ < schedule_.max_adaptations && can_move) {
    ++adaptations_;
    point_amplitude_a_ = next;
    limited_ = limited || backoffs_ > 0;
    phase_ = Phase::ramp;
    begin_ramp(next, schedule_.points[point_].ramp_samples);
    return;
  }
  const std::uint32_t idx = published_.load(std::memory_order_relaxed);
  if (idx < static_cast<std::uint32_t>(kMaxRecords)) {
    PointRecord& rec = records_[idx];
    rec.input = schedule_.inputs[input_slot_];
    rec.point_index = static_cast<std::uint16_t>(point_);
    rec.frequency_hz = schedule_.points[point_].frequency_hz;
    rec.amplitude_a = point_amplitude_a_;
    rec.adaptations = adaptations_;
    rec.backoffs = backoffs_;
    rec.amplitude_limited = limited_ || (!in_band && limited);
    rec.peak_displacement_m = peak_y_;
    rec.peak_current_a = peak_u_;
    rec.end_sample = elapsed_.load(std::memory_order_relaxed);
    rec.lock_in = r;
    published_.store(idx + 1, std::memory_order_release);
  }
  // The next frequency starts lower where this one came near the guard: a step of the grid towards a
  // mode can double the response faster than a back-off ramps down (the twin's x_ND at 514 Hz did).
  bool next_limited = false;
  const double cautious = adapted_amplitude(r, point_amplitude_a_, next_limited, kNextPointGrowth);
  advance_after_point(std::min(next, cautious), cautious < next * (1.0 - 1e-9));
}

bool SteppedSine::guard_armed(double envelope_used) const noexcept {
  const bool exciting = phase_ == Phase::ramp || phase_ == Phase::settle || phase_ == Phase::measure;
  if (!exciting || schedule_.envelope_guard >= 1.0 || backoffs_ >= kMaxBackoffs ||
      !(amplitude_a_ > schedule_.min_amplitude_a * (1.0 + 1e-9)))
    return false;
  // Resting after a back-off, only a response that keeps growing (half-way from the level that
  // triggered it to the envelope) backs off again: a mode driven far above the envelope's worth
  // still rings up after one halving.
  const double level = guard_rest_samples_ > 0 ? 0.5 * (backoff_level_ + 1.0) : schedule_.envelope_guard;
  return envelope_used > level;
}

void SteppedSine::back_off(double envelope_used) noexcept {
  backoff_level_ = envelope_used;
  ++backoffs_;
  limited_ = true;
  point_amplitude_a_ = std::max(schedule_.min_amplitude_a, 0.5 * amplitude_a_);
  phase_ = Phase::ramp;
  // As fast as an abort ramps (the response near a mode grows by the period): still a ramp, no jump.
  const PointTiming& pt = schedule_.points[point_];
  const std::uint32_t ramp = std::min(pt.ramp_samples, schedule_.abort_ramp_samples);
  begin_ramp(point_amplitude_a_, ramp);
  guard_rest_samples_ = ramp + pt.settle_samples;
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

double SteppedSine::step(CycleSignals& sig) noexcept {
  if (armed_) {
    armed_ = false;
    input_slot_ = 0;
    point_ = 0;
    n_ = 0;
    phase_offset_rad_ = 0.0;
    amplitude_a_ = 0.0;
    status_.store(RunStatus::running, std::memory_order_release);
    begin_point(0, schedule_.initial_amplitude_a);
  }
  if (phase_ == Phase::done) return 0.0;
  if (abort_requested_.load(std::memory_order_relaxed) && phase_ != Phase::stopping) {
    note_abort("", 0.0, 0.0);
    stop(AbortReason::requested);
  }

  const PointTiming& pt = schedule_.points[point_];
  const double theta = phase_offset_rad_ + kTwoPi * static_cast<double>(pt.periods_per_block) *
                                               static_cast<double>(n_) / pt.samples_per_block;
  const double s = std::sin(theta), c = std::cos(theta);
  if (phase_ != Phase::settle && phase_ != Phase::measure && ramp_pos_ < ramp_length_) {
    ++ramp_pos_;
    amplitude_a_ = ramp_from_a_ + (ramp_to_a_ - ramp_from_a_) * static_cast<double>(ramp_pos_) / ramp_length_;
  }
  const double d = amplitude_a_ * s;
  const int in = static_cast<int>(schedule_.inputs[input_slot_]);
  sig.current_a[in] += d;

  if (phase_ != Phase::stopping) {
    double peak_y = 0.0, peak_u = 0.0;
    int peak_y_channel = 0, peak_u_channel = 0;
    for (int k = 0; k < 5; ++k) {
      // a NaN sticks and leaves the envelope (no comparison with it holds)
      const double y = std::abs(sig.position_m[k]), u = std::abs(sig.current_a[k]);
      if (y > peak_y || std::isnan(y)) { peak_y = y; peak_y_channel = k; }
      if (u > peak_u || std::isnan(u)) { peak_u = u; peak_u_channel = k; }
    }
    if (!(peak_y <= schedule_.displacement_limit_m)) {
      note_abort(kPositionChannel[peak_y_channel], peak_y, schedule_.displacement_limit_m);
      stop(AbortReason::displacement_envelope);
    } else if (!(peak_u <= schedule_.current_limit_a)) {
      note_abort(kCurrentChannel[peak_u_channel], peak_u, schedule_.current_limit_a);
      stop(AbortReason::current_envelope);
    } else if (const double used = std::max(peak_y / schedule_.displacement_limit_m, peak_u / schedule_.current_limit_a);
               guard_armed(used)) {
      back_off(used);
    } else if (phase_ == Phase::measure) {
      ChannelSample x;
      for (int k = 0; k < 5; ++k) {
        x[ch_x_d + k] = sig.position_m[k];
        x[ch_i_x_d + k] = sig.current_a[k];
      }
      x[ch_excitation] = d;
      bank_.add(x, c, s);
      peak_y_ = std::max(peak_y_, peak_y);
      peak_u_ = std::max(peak_u_, peak_u);
    }
  }

  if (guard_rest_samples_ > 0) --guard_rest_samples_;
  if (++n_ >= pt.samples_per_block) n_ = 0;
  elapsed_.fetch_add(1, std::memory_order_relaxed);

  switch (phase_) {
    case Phase::ramp:
      if (ramp_pos_ >= ramp_length_) {
        phase_ = Phase::settle;
        phase_samples_left_ = pt.settle_samples;
      }
      break;
    case Phase::settle:
      if (phase_samples_left_ <= 1) {
        phase_ = Phase::measure;
        bank_.reset(pt.samples_per_block);
        target_blocks_ = schedule_.blocks;
        peak_y_ = peak_u_ = 0.0;
      } else {
        --phase_samples_left_;
      }
      break;
    case Phase::measure:
      if (bank_.blocks_done() >= target_blocks_) {
        const LockInResult r = bank_.result();
        const int in = static_cast<int>(schedule_.inputs[input_slot_]);
        const double g2 = std::clamp(r.coherence[ch_x_d + in], 1e-12, 1.0);
        const double rel_std = std::sqrt((1.0 - g2) / (static_cast<double>(r.blocks) * g2));
        const double extended_s = 2.0 * target_blocks_ * pt.samples_per_block * schedule_.sample_time_s;
        if (rel_std > schedule_.max_relative_std && target_blocks_ < schedule_.max_blocks &&
            extended_s <= schedule_.max_measure_s) {
          target_blocks_ = std::min(schedule_.max_blocks, 2 * target_blocks_);
        } else {
          finish_measurement();
        }
      }
      break;
    case Phase::ramp_down_point:
      if (ramp_pos_ >= ramp_length_) begin_point(point_ + 1, pending_amplitude_a_);
      break;
    case Phase::ramp_down_input:
      if (ramp_pos_ >= ramp_length_) {
        ++input_slot_;
        begin_point(0, schedule_.initial_amplitude_a);
      }
      break;
    case Phase::stopping:
      if (ramp_pos_ >= ramp_length_) {
        amplitude_a_ = 0.0;
        phase_ = Phase::done;
        status_.store(abort_reason() == AbortReason::none ? RunStatus::completed : RunStatus::aborted,
                      std::memory_order_release);
      }
      break;
    case Phase::done: break;
  }
  return d;
}

}  // namespace rt::excite
