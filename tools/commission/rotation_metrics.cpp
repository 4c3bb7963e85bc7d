#include "tools/commission/rotation_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace commission {

RotationMetrics rotation_metrics(const std::vector<rt::telemetry::Sample>& samples,
                                 const rt::loop::LevitationFrame& frame) {
  if (samples.size() < 2) throw std::invalid_argument("rotation_metrics: fewer than two samples");
  RotationMetrics m;
  m.samples = samples.size();
  const double n = static_cast<double>(samples.size());
  std::array<std::complex<double>, 4> position_sum{}, current_sum{};
  std::array<double, 4> mean{}, square{}, low{}, high{};
  low.fill(INFINITY);
  high.fill(-INFINITY);
  std::array<double, 4> current_mean{};
  std::array<double, 2> current_square{};
  double unwrapped = 0.0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const auto& s = samples[k];
    if (k > 0) {
      double step = s.rotor_angle_rad - samples[k - 1].rotor_angle_rad;
      step = std::remainder(step, 2.0 * std::numbers::pi);
      unwrapped += step;
    }
    const std::complex<double> rotor = std::polar(1.0, -s.rotor_angle_rad);
    for (int i = 0; i < 4; ++i) {
      const double p = s.position_m[static_cast<std::size_t>(i)];
      position_sum[static_cast<std::size_t>(i)] += p * rotor;
      mean[static_cast<std::size_t>(i)] += p;
      square[static_cast<std::size_t>(i)] += p * p;
      low[static_cast<std::size_t>(i)] = std::min(low[static_cast<std::size_t>(i)], p);
      high[static_cast<std::size_t>(i)] = std::max(high[static_cast<std::size_t>(i)], p);
    }
    const double electrical = rt::loop::electrical_angle(frame, s.rotor_angle_rad);
    for (std::size_t e = 0; e < 2; ++e) {
      const auto& dq = s.current_meas_dq_a[e];
      const rt::loop::XyPair xy = rt::loop::dq_to_xy({dq[0], dq[1]}, electrical);
      current_sum[2 * e] += xy.x * rotor;
      current_sum[2 * e + 1] += xy.y * rotor;
      current_mean[2 * e] += xy.x;
      current_mean[2 * e + 1] += xy.y;
      current_square[e] += dq[0] * dq[0] + dq[1] * dq[1];
      const double orbit = std::sqrt(std::pow(s.position_m[2 * e] - s.reference_m[2 * e], 2) +
                                     std::pow(s.position_m[2 * e + 1] - s.reference_m[2 * e + 1], 2));
      m.ends[e].orbit_peak_m = std::max(m.ends[e].orbit_peak_m, orbit);
    }
  }
  m.revolutions = std::abs(unwrapped) / (2.0 * std::numbers::pi);
  const double duration_s = samples.back().time_s - samples.front().time_s;
  if (duration_s > 0.0) m.mean_speed_rad_s = unwrapped / duration_s;
  for (std::size_t e = 0; e < 2; ++e) {
    EndRotationMetrics& end = m.ends[e];
    for (std::size_t a = 0; a < 2; ++a) {
      const std::size_t i = 2 * e + a;
      end.position_1x_m[a] = position_sum[i] * (2.0 / n);
      const double mu = mean[i] / n;
      end.position_rms_m[a] = std::sqrt(std::max(0.0, square[i] / n - mu * mu));
      end.position_half_peak_to_peak_m[a] = 0.5 * (high[i] - low[i]);
      end.current_1x_a[a] = current_sum[i] * (2.0 / n);
    }
    end.sync_amplitude_m = std::max(std::abs(end.position_1x_m[0]), std::abs(end.position_1x_m[1]));
    end.current_1x_amplitude_a = std::max(std::abs(end.current_1x_a[0]), std::abs(end.current_1x_a[1]));
    end.mean_current_a = std::hypot(current_mean[2 * e] / n, current_mean[2 * e + 1] / n);
    end.rms_current_a = std::sqrt(current_square[e] / n);
  }
  return m;
}

}  // namespace commission
