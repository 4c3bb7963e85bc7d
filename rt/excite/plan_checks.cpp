#include "rt/excite/plan_checks.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace rt::excite {

PlanError::PlanError(std::string field, double value, const std::string& what)
    : std::invalid_argument(what), field_(std::move(field)), value_(value) {}

}  // namespace rt::excite

namespace rt::excite::plan {

void bad(const char* field, double value, const char* reason) {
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

void require_int_range(const char* field, int v, int lo, int hi, const char* reason) {
  if (v < lo || v > hi) bad(field, v, reason);
}

std::uint32_t samples_for(double seconds, double sample_time_s) {
  return static_cast<std::uint32_t>(std::max(1.0, std::ceil(seconds / sample_time_s - 1e-9)));
}

void check_envelope(double displacement_limit_m, double current_limit_a, double envelope_guard, double abort_ramp_s) {
  require_positive("displacement_limit_m", displacement_limit_m);
  require_positive("current_limit_a", current_limit_a);
  if (!std::isfinite(envelope_guard) || envelope_guard < 0.1 || envelope_guard > 1.0)
    bad("envelope_guard", envelope_guard, "must be in [0.1, 1]");
  require_positive("abort_ramp_s", abort_ramp_s);
}

void check_band(double f_min_hz, double f_max_hz, int points, int max_points, const std::vector<double>& extra_hz,
                double highest_hz, const char* high_reason, const char* extra_reason) {
  require_positive("f_min_hz", f_min_hz);
  require_positive("f_max_hz", f_max_hz);
  if (f_max_hz < f_min_hz) bad("f_max_hz", f_max_hz, "must be >= f_min_hz");
  if (f_max_hz > highest_hz) bad("f_max_hz", f_max_hz, high_reason);
  if (points < 1 || points > max_points) {
    const std::string reason = "must be 1.." + std::to_string(max_points);
    bad("points", points, reason.c_str());
  }
  if (points == 1 && f_max_hz != f_min_hz) bad("points", points, "one point needs f_min_hz == f_max_hz");
  for (double f : extra_hz)
    if (!std::isfinite(f) || f <= 0.0 || f > highest_hz) bad("extra_frequencies_hz", f, extra_reason);
}

std::vector<double> requested_frequencies(double f_min_hz, double f_max_hz, int points, const std::vector<double>& extra_hz) {
  std::vector<double> requested;
  for (int k = 0; k < points; ++k) {
    const double t = points == 1 ? 0.0 : static_cast<double>(k) / (points - 1);
    requested.push_back(f_min_hz * std::pow(f_max_hz / f_min_hz, t));
  }
  requested.insert(requested.end(), extra_hz.begin(), extra_hz.end());
  std::sort(requested.begin(), requested.end());
  return requested;
}

}  // namespace rt::excite::plan
