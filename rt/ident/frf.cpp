#include "rt/ident/frf.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/LU>
#include <Eigen/SVD>

namespace rt::ident {

using excite::ExcitationInput;
using excite::PointRecord;

std::vector<PointRecord> collect_records(const excite::SteppedSine& generator) {
  const std::uint32_t n = generator.records_published();
  std::vector<PointRecord> out;
  out.reserve(n);
  for (std::uint32_t i = 0; i < n; ++i) out.push_back(generator.record(i));
  return out;
}

namespace {
// Coherent frequencies are exact rationals P/(N·T_s); key them with a relative tolerance.
long long frequency_key(double f) { return std::llround(f * 1e6); }
}  // namespace

FrfEstimate estimate_frf(const std::vector<PointRecord>& records) {
  FrfEstimate est;
  std::map<long long, std::array<const PointRecord*, excite::kInputCount>> by_frequency;
  for (const PointRecord& r : records) {
    auto& slot = by_frequency[frequency_key(r.frequency_hz)];
    slot[static_cast<int>(r.input)] = &r;  // a repeated frequency keeps the later record
  }
  for (const auto& [key, slot] : by_frequency) {
    (void)key;
    bool complete = true;
    for (int j = 0; j < 4; ++j) complete = complete && slot[j] != nullptr;
    if (complete) {
      FrfPoint p;
      p.frequency_hz = slot[0]->frequency_hz;
      Matrix4cd y, u;
      for (int j = 0; j < 4; ++j) {
        const excite::LockInResult& li = slot[j]->lock_in;
        const std::complex<double> d = li.mean[excite::ch_excitation];
        const double m = std::max<double>(1.0, li.blocks);
        for (int i = 0; i < 4; ++i) {
          y(i, j) = li.mean[excite::ch_x_d + i];
          u(i, j) = li.mean[excite::ch_i_x_d + i];
          p.input_sensitivity(i, j) = u(i, j) / d;
          p.process_sensitivity(i, j) = y(i, j) / d;
          const double g2 = std::clamp(li.coherence[excite::ch_x_d + i], 1e-12, 1.0);
          p.coherence(i, j) = g2;
          p.relative_std(i, j) = std::sqrt((1.0 - g2) / (2.0 * m * g2));
        }
        p.amplitude_a(j) = slot[j]->amplitude_a;
      }
      Eigen::JacobiSVD<Matrix4cd> svd(u);
      const auto sv = svd.singularValues();
      p.condition_u = sv(3) > 0.0 ? sv(0) / sv(3) : INFINITY;
      p.plant = y * u.inverse();
      est.radial.push_back(p);
    }
    if (const PointRecord* a = slot[static_cast<int>(ExcitationInput::axial)]) {
      AxialFrfPoint p;
      p.frequency_hz = a->frequency_hz;
      const auto& li = a->lock_in;
      p.plant = li.mean[excite::ch_z] / li.mean[excite::ch_i_z];
      p.input_sensitivity = li.mean[excite::ch_i_z] / li.mean[excite::ch_excitation];
      p.coherence = li.coherence[excite::ch_z];
      p.amplitude_a = a->amplitude_a;
      est.axial.push_back(p);
    }
  }
  return est;
}

}  // namespace rt::ident
