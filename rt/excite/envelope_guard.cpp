#include "rt/excite/envelope_guard.hpp"

#include <algorithm>
#include <cmath>

namespace rt::excite {

EnvelopeVerdict EnvelopeGuard::watch(const CycleSignals& sig, bool may_back_off, CyclePeaks& p) const noexcept {
  p = CyclePeaks{};
  for (int k = 0; k < 5; ++k) {
    // a NaN sticks and leaves the envelope (no comparison with it holds)
    const double y = std::abs(sig.position_m[k]), u = std::abs(sig.current_a[k]);
    if (y > p.displacement_m || std::isnan(y)) {
      p.displacement_m = y;
      p.displacement_channel = k;
    }
    if (u > p.current_a || std::isnan(u)) {
      p.current_a = u;
      p.current_channel = k;
    }
  }
  if (!(p.displacement_m <= limits_.displacement_limit_m)) return EnvelopeVerdict::displacement_abort;
  if (!(p.current_a <= limits_.current_limit_a)) return EnvelopeVerdict::current_abort;
  p.envelope_used = std::max(p.displacement_m / limits_.displacement_limit_m, p.current_a / limits_.current_limit_a);
  if (!may_back_off || limits_.envelope_guard >= 1.0 || backoffs_ >= kMaxBackoffs) return EnvelopeVerdict::inside;
  const double level = rest_samples_ > 0 ? 0.5 * (backoff_level_ + 1.0) : limits_.envelope_guard;
  return p.envelope_used > level ? EnvelopeVerdict::back_off : EnvelopeVerdict::inside;
}

void EnvelopeGuard::backed_off(double envelope_used, std::uint32_t rest_samples) noexcept {
  backoff_level_ = envelope_used;
  ++backoffs_;
  rest_samples_ = rest_samples;
}

}  // namespace rt::excite
