#include "rt/design/design_error.hpp"

#include <cmath>

namespace rt::design {

const char* to_string(DesignErrorCode code) {
  switch (code) {
    case DesignErrorCode::invalid_input: return "invalid_input";
    case DesignErrorCode::dimension_mismatch: return "dimension_mismatch";
    case DesignErrorCode::non_finite: return "non_finite";
    case DesignErrorCode::not_stabilisable: return "not_stabilisable";
    case DesignErrorCode::not_detectable: return "not_detectable";
    case DesignErrorCode::riccati_failed: return "riccati_failed";
    case DesignErrorCode::placement_failed: return "placement_failed";
    case DesignErrorCode::uncontrollable: return "uncontrollable";
    case DesignErrorCode::unstable_result: return "unstable_result";
  }
  return "unknown";
}

void require_positive(const char* field, double value) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw DesignError(DesignErrorCode::invalid_input, field, "= " + std::to_string(value) + ": must be finite and > 0");
  }
}

}  // namespace rt::design
