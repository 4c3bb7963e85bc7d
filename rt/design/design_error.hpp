#pragma once
/// @file
/// The one error type of controller design. Design runs off the realtime cycle, so it throws; the
/// server turns it into application/problem+json. Every message names the field and the value.

#include <stdexcept>
#include <string>

namespace rt::design {

enum class DesignErrorCode {
  invalid_input,        ///< a scalar or option out of range (field names it)
  dimension_mismatch,   ///< matrix sizes do not agree
  non_finite,           ///< NaN or Inf in an input matrix
  not_stabilisable,     ///< (Φ, Γ) has an uncontrollable mode on or outside the unit circle
  not_detectable,       ///< (Φ, Q) or (Φ, C) has an unobservable unstable mode
  riccati_failed,       ///< SB02OD reported failure or the result did not check out
  placement_failed,     ///< SB01BD / KNV could not assign the requested poles
  uncontrollable,       ///< modes that cannot be moved by feedback
  unstable_result,      ///< the designed loop is not asymptotically stable
};

const char* to_string(DesignErrorCode code);

class DesignError : public std::runtime_error {
 public:
  DesignError(DesignErrorCode code, std::string field, const std::string& message)
      : std::runtime_error(field + ": " + message), code_(code), field_(std::move(field)) {}
  DesignErrorCode code() const noexcept { return code_; }
  const std::string& field() const noexcept { return field_; }

 private:
  DesignErrorCode code_;
  std::string field_;
};

/// Throws DesignError (invalid_input) naming `field` unless `value` is finite and > 0: the one
/// positivity check of design inputs (radial design, retune).
void require_positive(const char* field, double value);

}  // namespace rt::design
