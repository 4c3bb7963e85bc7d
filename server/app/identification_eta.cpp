#include "server/app/identification_eta.hpp"

#include <algorithm>
#include <cmath>

namespace server::app {

IdentificationEta::IdentificationEta(const rt::excite::SteppedSineSchedule& s, double prior_ratio, double prior_weight_s)
    : points_per_input_(std::max(1, s.point_count)), prior_ratio_(prior_ratio), prior_weight_s_(prior_weight_s) {
  for (int input = 0; input < s.input_count; ++input)
    for (int k = 0; k < s.point_count; ++k) {
      const auto& p = s.points[k];
      std::uint64_t samples = p.ramp_samples + p.settle_samples + static_cast<std::uint64_t>(s.blocks) * p.samples_per_block;
      if (k == s.point_count - 1) samples += p.ramp_samples;  // ramp to zero before the next input
      nominal_s_.push_back(static_cast<double>(samples) * s.sample_time_s);
      frequency_hz_.push_back(p.frequency_hz);
      nominal_total_s_ += nominal_s_.back();
    }
}

IdentificationEta::IdentificationEta(const rt::excite::MultisineSchedule& s) : prior_ratio_(1.0), prior_weight_s_(5.0) {
  const double ts = s.sample_time_s;
  const double lead = static_cast<double>(s.ramp_samples + s.settle_samples);
  const double shaping = s.shaping_periods * (lead + s.period_samples) * ts;
  const double block = (lead + static_cast<double>(s.periods) * s.period_samples) * ts;
  const int lines = std::max(1, s.line_count());
  // A block's records end together: its first record carries the whole block (so the time left falls
  // while the block is measured), the others none. One "input" of the stepped-sine form holds every
  // record, so no record predicts another by index; the learned ratio does.
  points_per_input_ = lines * s.blocks;
  for (int b = 0; b < s.blocks; ++b) {
    const double length = block + (b == 0 ? shaping : 0.0) + (b == s.blocks - 1 ? s.ramp_samples * ts : 0.0);
    for (int l = 0; l < lines; ++l) {
      nominal_s_.push_back(l == 0 ? length : 0.0);
      frequency_hz_.push_back(s.frequency_hz(s.excited[static_cast<std::size_t>(l)]));
      nominal_total_s_ += nominal_s_.back();
    }
  }
}

void IdentificationEta::record_finished(double end_rig_s) {
  if (published_ >= nominal_s_.size()) return;
  measured_s_.push_back(std::max(0.0, end_rig_s - last_end_rig_s_));
  nominal_done_s_ += nominal_s_[published_];
  ++published_;
  last_end_rig_s_ = std::max(last_end_rig_s_, end_rig_s);
}

void IdentificationEta::observe(double rig_elapsed_s, double wall_elapsed_s) {
  rig_elapsed_s_ = std::max(rig_elapsed_s, last_end_rig_s_);
  wall_elapsed_s_ = wall_elapsed_s;
}

double IdentificationEta::ratio() const {
  return (last_end_rig_s_ + prior_ratio_ * prior_weight_s_) / (nominal_done_s_ + prior_weight_s_);
}

double IdentificationEta::predicted_s(std::size_t record) const {
  const std::size_t k = record % static_cast<std::size_t>(points_per_input_);
  double sum = 0.0;
  int n = 0;
  for (std::size_t done = k; done < measured_s_.size(); done += points_per_input_) {
    sum += measured_s_[done];
    ++n;
  }
  return n > 0 ? sum / n : nominal_s_[record] * ratio();
}

double IdentificationEta::point_s_near(double f) const {
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < measured_s_.size(); ++i)
    if (std::abs(frequency_hz_[i] - f) <= 0.25 * f) {
      sum += measured_s_[i];
      ++n;
    }
  if (n > 0) return sum / n;
  if (nominal_s_.empty()) return 0.0;
  std::size_t nearest = 0;
  for (std::size_t i = 1; i < nominal_s_.size(); ++i)
    if (std::abs(frequency_hz_[i] - f) < std::abs(frequency_hz_[nearest] - f)) nearest = i;
  return predicted_s(nearest);
}

double IdentificationEta::rig_time_left_s() const {
  if (published_ >= nominal_s_.size()) return 0.0;
  double after_current = 0.0;
  for (std::size_t i = published_ + 1; i < nominal_s_.size(); ++i) after_current += predicted_s(i);
  // The point in progress: its prediction minus the time already spent on it (not below zero).
  const double current_left = std::max(0.0, predicted_s(published_) - (rig_elapsed_s_ - last_end_rig_s_));
  return after_current + current_left;
}

double IdentificationEta::wall_per_rig() const {
  return rig_elapsed_s_ > 0.2 && wall_elapsed_s_ > 0.0 ? wall_elapsed_s_ / rig_elapsed_s_ : 1.0;
}

double IdentificationEta::fraction() const {
  if (published_ >= nominal_s_.size()) return 1.0;
  const double total = planned_rig_s();
  return total > 0 ? std::clamp(rig_elapsed_s_ / total, 0.0, 1.0) : 0.0;
}

}  // namespace server::app
