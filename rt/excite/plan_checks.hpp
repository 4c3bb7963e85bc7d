#pragma once
/// @file
/// What the excitation plans share off the cycle: field checks that throw `PlanError` naming the
/// first bad field, and the requested frequency grid (log grid plus extra frequencies).

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace rt::excite {

/// What compile_plan / compile_multisine_plan throw for the first bad field: the plan member at
/// fault, its value and the reason; what() reads "field = value: reason".
class PlanError : public std::invalid_argument {
 public:
  PlanError(std::string field, double value, const std::string& what);
  const std::string& field() const noexcept { return field_; }
  double value() const noexcept { return value_; }

 private:
  std::string field_;
  double value_;
};

}  // namespace rt::excite

namespace rt::excite::plan {

[[noreturn]] void bad(const char* field, double value, const char* reason);
void require_positive(const char* field, double value);
void require_non_negative(const char* field, double value);
void require_int_range(const char* field, int value, int lo, int hi, const char* reason);

/// Samples covering at least `seconds` (at least one).
std::uint32_t samples_for(double seconds, double sample_time_s);

/// The abort envelope and its guard (shared by every method).
void check_envelope(double displacement_limit_m, double current_limit_a, double envelope_guard, double abort_ramp_s);
/// f_min_hz, f_max_hz, points (≤ max_points), extra_frequencies_hz, all in (0, highest_hz] (every
/// plan names its band's ends so); `high_reason` / `extra_reason` say why a frequency above
/// highest_hz is refused.
void check_band(double f_min_hz, double f_max_hz, int points, int max_points, const std::vector<double>& extra_hz,
                double highest_hz, const char* high_reason, const char* extra_reason);

/// `points` log-spaced from f_min_hz to f_max_hz (one point: f_min_hz), the extra frequencies merged, sorted.
std::vector<double> requested_frequencies(double f_min_hz, double f_max_hz, int points, const std::vector<double>& extra_hz);

}  // namespace rt::excite::plan
