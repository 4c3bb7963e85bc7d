#include "rt/ident/iso_zones.hpp"

#include <cmath>
#include <stdexcept>

namespace rt::ident {

namespace {
const char* kSource =
    "ISO 14839 zone limits as quoted in shared/notes/control-and-identification.md section 3 "
    "(secondary sources, not verified against the standard's text)";
}

ZoneLimits iso14839_3_sensitivity_limits() {
  return {3.0, 4.0, 5.0, "peak |S| per axis (ratio; 9.5/12/14 dB)", std::string("ISO 14839-3:2006; ") + kSource};
}

ZoneLimits iso14839_2_displacement_limits(double c_min) {
  if (!std::isfinite(c_min) || c_min <= 0.0)
    throw std::invalid_argument("min_clearance_m = " + std::to_string(c_min) + ": must be finite and > 0");
  return {0.3 * c_min, 0.4 * c_min, 0.5 * c_min, "0-peak displacement at the sensors (m), 0.3/0.4/0.5 C_min",
          std::string("ISO 14839-2:2004; ") + kSource};
}

IsoZone classify(double v, const ZoneLimits& l) {
  if (!std::isfinite(v)) return IsoZone::D;
  if (v <= l.ab) return IsoZone::A;
  if (v <= l.bc) return IsoZone::B;
  if (v <= l.cd) return IsoZone::C;
  return IsoZone::D;
}

char to_char(IsoZone z) { return static_cast<char>(z); }

}  // namespace rt::ident
