#pragma once
/// @file
/// ISO 14839 evaluation zones (A best … D worst).
///
/// Limits used (stated in every result) — from /work/shared/notes/control-and-identification.md §3,
/// which quotes secondary sources and marks them NOT verified against the purchased standards' text:
///   ISO 14839-3:2006, peak of the sensitivity function per axis: A/B 3.0 (9.5 dB), B/C 4.0 (12 dB),
///                     C/D 5.0 (14 dB)
///   ISO 14839-2:2004, rotor displacement at the sensors relative to the minimum clearance C_min:
///                     A/B 0.3·C_min, B/C 0.4·C_min, C/D 0.5·C_min. The quantity used here is the
///                     0-peak displacement (max |(x, y)| over the record); whether the standard means
///                     0-peak or peak-to-peak must be checked against its text.

#include <string>

namespace rt::ident {

enum class IsoZone : char { A = 'A', B = 'B', C = 'C', D = 'D' };

struct ZoneLimits {
  double ab = 0.0, bc = 0.0, cd = 0.0;  ///< upper bounds of zones A, B, C
  std::string quantity;                 ///< what is compared, with unit
  std::string source;                   ///< where the numbers come from
};

ZoneLimits iso14839_3_sensitivity_limits();
/// `min_clearance_m` = C_min; throws std::invalid_argument("min_clearance_m = …") if not > 0.
ZoneLimits iso14839_2_displacement_limits(double min_clearance_m);

/// Zone of a value (values at a limit belong to the better zone). Non-finite → D.
IsoZone classify(double value, const ZoneLimits& limits);
char to_char(IsoZone z);

}  // namespace rt::ident
