#include "rt/excite/multisine.hpp"

#include <algorithm>
#include <cmath>

namespace rt::excite {

bool Multisine::load(const MultisineSchedule& schedule) {
  if (status() == RunStatus::running || armed_) return false;
  schedule_ = schedule;
  const std::size_t n = schedule_.period_samples;
  tables_.assign(2 * kRadialInputCount * n, 0.0);
  const int measurements = schedule_.shaping_periods + schedule_.blocks;
  recording_per_channel_ = region_offset(measurements);
  recording_.assign(kRecordedChannels * recording_per_channel_, 0.0f);
  measurements_.assign(static_cast<std::size_t>(measurements), MultisineMeasurement{});
  measured_.store(0, std::memory_order_release);
  committed_bank_.store(0, std::memory_order_release);
  commits_.store(0, std::memory_order_release);
  holding_.store(false, std::memory_order_release);
  elapsed_.store(0, std::memory_order_relaxed);
  abort_reason_.store(AbortReason::none, std::memory_order_release);
  abort_at_ = AbortSnapshot{};
  abort_requested_.store(false, std::memory_order_relaxed);
  status_.store(RunStatus::idle, std::memory_order_release);
  guard_.configure(schedule_.envelope);
  phase_ = Phase::done;
  return true;
}

std::size_t Multisine::region_offset(int m) const noexcept {
  const std::size_t n = schedule_.period_samples;
  const int s = schedule_.shaping_periods;
  if (m <= s) return static_cast<std::size_t>(m) * n;
  return static_cast<std::size_t>(s) * n + static_cast<std::size_t>(m - s) * schedule_.periods * n;
}

std::uint32_t Multisine::region_periods(int m) const noexcept {
  return m < schedule_.shaping_periods ? 1u : static_cast<std::uint32_t>(schedule_.periods);
}

std::span<double> Multisine::staging_table(int input) {
  const int bank = 1 - committed_bank_.load(std::memory_order_acquire);
  const std::size_t n = schedule_.period_samples;
  return {tables_.data() + (static_cast<std::size_t>(bank) * kRadialInputCount + input) * n, n};
}

std::span<const double> Multisine::table(int bank, int input) const noexcept {
  const std::size_t n = schedule_.period_samples;
  return {tables_.data() + (static_cast<std::size_t>(bank) * kRadialInputCount + input) * n, n};
}

std::span<const float> Multisine::recorded(std::uint32_t i, int channel) const noexcept {
  const int m = static_cast<int>(i);
  return {recording_.data() + static_cast<std::size_t>(channel) * recording_per_channel_ + region_offset(m),
          static_cast<std::size_t>(region_periods(m)) * schedule_.period_samples};
}

void Multisine::commit_tables() noexcept {
  committed_bank_.store(1 - committed_bank_.load(std::memory_order_relaxed), std::memory_order_release);
  commits_.fetch_add(1, std::memory_order_acq_rel);
}

void Multisine::start() noexcept {
  if (schedule_.period_samples == 0 || schedule_.excited.empty()) return;
  armed_ = true;
}

Multisine::Pattern Multisine::pattern_of_block(int block, int bank) const noexcept {
  Pattern p;
  p.bank = bank;
  for (int i = 0; i < kRadialInputCount; ++i) p.sign[i] = block_sign(i, block);
  return p;
}

void Multisine::ramp_scale(double to, std::uint32_t samples) noexcept {
  scale_from_ = scale_;
  scale_to_ = to;
  scale_len_ = std::max<std::uint32_t>(1, samples);
  scale_pos_ = 0;
}

void Multisine::cross_fade_to(const Pattern& to) noexcept {
  from_ = to_;
  to_ = to;
  fade_len_ = std::max<std::uint32_t>(1, schedule_.ramp_samples);
  fade_pos_ = 0;
}

void Multisine::begin_measurement(int index) noexcept {
  measurement_ = index;
  recorded_ = 0;
  guard_.reset();
  phase_ = Phase::ramp;
}

void Multisine::begin_run() noexcept {
  armed_ = false;
  n_ = 0;
  commits_seen_ = commits_.load(std::memory_order_acquire);
  to_ = from_ = pattern_of_block(0, committed_bank_.load(std::memory_order_acquire));
  fade_pos_ = fade_len_ = 0;
  scale_ = 0.0;
  ramp_scale(1.0, schedule_.ramp_samples);
  status_.store(RunStatus::running, std::memory_order_release);
  begin_measurement(0);
}

void Multisine::note_abort(const char* channel, double value, double limit) noexcept {
  abort_at_.input = ExcitationInput::x_d;
  abort_at_.block = static_cast<std::int16_t>(std::max(0, measurement_ - schedule_.shaping_periods));
  switch (phase_) {
    case Phase::ramp: abort_at_.phase = measurement_ < schedule_.shaping_periods ? "ramp before a shaping period" : "ramp"; break;
    case Phase::settle: abort_at_.phase = "settle"; break;
    case Phase::measure: abort_at_.phase = measurement_ < schedule_.shaping_periods ? "shaping period" : "measure"; break;
    case Phase::hold: abort_at_.phase = "wait for the shaped amplitudes"; break;
    case Phase::stopping: abort_at_.phase = "stop"; break;
    case Phase::done: abort_at_.phase = "done"; break;
  }
  abort_at_.channel = channel;
  abort_at_.value = value;
  abort_at_.limit = limit;
  abort_at_.amplitude_a = scale_;
  abort_at_.sample = elapsed_.load(std::memory_order_relaxed);
}

void Multisine::stop(AbortReason reason) noexcept {
  if (reason != AbortReason::none) abort_reason_.store(reason, std::memory_order_release);
  holding_.store(false, std::memory_order_release);
  ramp_scale(0.0, reason == AbortReason::none ? schedule_.ramp_samples : schedule_.abort_ramp_samples);
  phase_ = Phase::stopping;
}

void Multisine::back_off(double envelope_used) noexcept {
  // Ramped as fast as an abort (a mode's response grows by the period); the measurement starts afresh.
  const std::uint32_t ramp = std::min(schedule_.ramp_samples, schedule_.abort_ramp_samples);
  ramp_scale(0.5 * scale_, ramp);
  guard_.backed_off(envelope_used, ramp + schedule_.settle_samples);
  if (phase_ != Phase::hold) {
    recorded_ = 0;
    phase_ = Phase::ramp;
  }
}

void Multisine::excite(CycleSignals& sig) noexcept {
  if (scale_pos_ < scale_len_) {
    ++scale_pos_;
    scale_ = scale_from_ + (scale_to_ - scale_from_) * static_cast<double>(scale_pos_) / scale_len_;
  }
  double alpha = 1.0;
  if (fade_pos_ < fade_len_) {
    ++fade_pos_;
    alpha = static_cast<double>(fade_pos_) / fade_len_;
  }
  const std::size_t n = schedule_.period_samples;
  const double* from = tables_.data() + static_cast<std::size_t>(from_.bank) * kRadialInputCount * n + n_;
  const double* to = tables_.data() + static_cast<std::size_t>(to_.bank) * kRadialInputCount * n + n_;
  for (int i = 0; i < kRadialInputCount; ++i) {
    const double v = (1.0 - alpha) * from_.sign[i] * from[i * n] + alpha * to_.sign[i] * to[i * n];
    sig.current_a[i] += scale_ * v;
  }
}

bool Multisine::watch_envelope(const CycleSignals& sig, CyclePeaks& peaks) noexcept {
  const bool may_back_off = phase_ != Phase::stopping && phase_ != Phase::done;
  switch (guard_.watch(sig, may_back_off, peaks)) {
    case EnvelopeVerdict::displacement_abort:
      note_abort(kPositionChannelName[peaks.displacement_channel], peaks.displacement_m, schedule_.envelope.displacement_limit_m);
      stop(AbortReason::displacement_envelope);
      return false;
    case EnvelopeVerdict::current_abort:
      note_abort(kCurrentChannelName[peaks.current_channel], peaks.current_a, schedule_.envelope.current_limit_a);
      stop(AbortReason::current_envelope);
      return false;
    case EnvelopeVerdict::back_off:
      back_off(peaks.envelope_used);
      return false;
    case EnvelopeVerdict::inside: break;
  }
  return true;
}

void Multisine::record(const CycleSignals& sig, const CyclePeaks& peaks) noexcept {
  const std::size_t at = region_offset(measurement_) + recorded_;
  for (int c = 0; c < kRadialInputCount; ++c) {
    recording_[static_cast<std::size_t>(c) * recording_per_channel_ + at] = static_cast<float>(sig.position_m[c]);
    recording_[static_cast<std::size_t>(c + kRadialInputCount) * recording_per_channel_ + at] =
        static_cast<float>(sig.current_a[c]);
  }
  ++recorded_;
  peak_y_ = std::max(peak_y_, peaks.displacement_m);
  peak_u_ = std::max(peak_u_, peaks.current_a);
}

void Multisine::finish_measurement() noexcept {
  MultisineMeasurement& m = measurements_[static_cast<std::size_t>(measurement_)];
  const int s = schedule_.shaping_periods;
  m.block = measurement_ < s ? -1 : measurement_ - s;
  m.shaping_index = measurement_ < s ? measurement_ : -1;
  m.first_index = first_index_;
  m.periods = region_periods(measurement_);
  m.scale = scale_;
  m.bank = to_.bank;
  m.backoffs = guard_.backoffs();
  m.peak_displacement_m = peak_y_;
  m.peak_current_a = peak_u_;
  m.end_sample = elapsed_.load(std::memory_order_relaxed);
  measured_.store(static_cast<std::uint32_t>(measurement_ + 1), std::memory_order_release);
  if (measurement_ < s) {
    phase_ = Phase::hold;
    holding_.store(true, std::memory_order_release);
  } else if (measurement_ + 1 < s + schedule_.blocks) {
    cross_fade_to(pattern_of_block(measurement_ + 1 - s, to_.bank));
    begin_measurement(measurement_ + 1);
  } else {
    stop(AbortReason::none);
  }
}

void Multisine::on_ramp() noexcept {
  if (ramping()) return;
  phase_ = Phase::settle;
  settle_left_ = schedule_.settle_samples;
}

void Multisine::on_settle() noexcept {
  if (settle_left_ > 1) {
    --settle_left_;
    return;
  }
  phase_ = Phase::measure;
  first_index_ = n_;
  recorded_ = 0;
  peak_y_ = peak_u_ = 0.0;
}

void Multisine::on_hold() noexcept {
  const std::uint32_t commits = commits_.load(std::memory_order_acquire);
  if (commits == commits_seen_) return;
  commits_seen_ = commits;
  holding_.store(false, std::memory_order_release);
  Pattern next = to_;
  next.bank = committed_bank_.load(std::memory_order_acquire);
  cross_fade_to(next);
  ramp_scale(1.0, schedule_.ramp_samples);   // the shaped amplitudes already keep the peaks in the band
  begin_measurement(measurement_ + 1);
}

void Multisine::on_stopping() noexcept {
  if (ramping()) return;
  scale_ = 0.0;
  phase_ = Phase::done;
  status_.store(abort_reason() == AbortReason::none ? RunStatus::completed : RunStatus::aborted, std::memory_order_release);
}

void Multisine::step(CycleSignals& sig) noexcept {
  if (armed_) begin_run();
  if (phase_ == Phase::done) return;
  if (abort_requested_.load(std::memory_order_relaxed) && phase_ != Phase::stopping) {
    note_abort("", 0.0, 0.0);
    stop(AbortReason::requested);
  }
  excite(sig);
  if (phase_ != Phase::stopping) {
    CyclePeaks peaks;
    if (watch_envelope(sig, peaks) && phase_ == Phase::measure) record(sig, peaks);
  }
  guard_.tick();
  if (++n_ >= schedule_.period_samples) n_ = 0;
  elapsed_.fetch_add(1, std::memory_order_relaxed);

  switch (phase_) {
    case Phase::ramp: on_ramp(); break;
    case Phase::settle: on_settle(); break;
    case Phase::measure:
      if (recorded_ >= static_cast<std::size_t>(region_periods(measurement_)) * schedule_.period_samples) finish_measurement();
      break;
    case Phase::hold: on_hold(); break;
    case Phase::stopping: on_stopping(); break;
    case Phase::done: break;
  }
}

}  // namespace rt::excite
