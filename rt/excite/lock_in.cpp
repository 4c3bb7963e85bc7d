#include "rt/excite/lock_in.hpp"

#include <algorithm>

namespace rt::excite {

void LockInBank::reset(std::uint32_t samples_per_block) noexcept {
  n_per_block_ = samples_per_block > 0 ? samples_per_block : 1;
  n_in_block_ = 0;
  blocks_ = 0;
  block_re_.fill(0.0);
  block_im_.fill(0.0);
  sum_re_.fill(0.0);
  sum_im_.fill(0.0);
  sum_power_.fill(0.0);
}

void LockInBank::add(const ChannelSample& sample, double cos_theta, double sin_theta) noexcept {
  // x·e^{−jθ} = x·cosθ − j·x·sinθ
  for (int c = 0; c < kChannelCount; ++c) {
    block_re_[c] += sample[c] * cos_theta;
    block_im_[c] -= sample[c] * sin_theta;
  }
  if (++n_in_block_ < n_per_block_) return;
  const double scale = 2.0 / static_cast<double>(n_per_block_);
  for (int c = 0; c < kChannelCount; ++c) {
    const double re = block_re_[c] * scale, im = block_im_[c] * scale;
    sum_re_[c] += re;
    sum_im_[c] += im;
    sum_power_[c] += re * re + im * im;
  }
  block_re_.fill(0.0);
  block_im_.fill(0.0);
  n_in_block_ = 0;
  ++blocks_;
}

LockInResult LockInBank::result() const noexcept {
  LockInResult r;
  r.blocks = blocks_;
  r.samples_per_block = n_per_block_;
  if (blocks_ == 0) return r;
  const double m = static_cast<double>(blocks_);
  for (int c = 0; c < kChannelCount; ++c) {
    r.mean[c] = {sum_re_[c] / m, sum_im_[c] / m};
    const double num = sum_re_[c] * sum_re_[c] + sum_im_[c] * sum_im_[c];
    r.coherence[c] = sum_power_[c] > 0.0 ? num / (m * sum_power_[c]) : 0.0;
    r.variance[c] = blocks_ > 1 ? std::max(0.0, sum_power_[c] - num / m) / (m * (m - 1.0)) : 0.0;
  }
  return r;
}

}  // namespace rt::excite
