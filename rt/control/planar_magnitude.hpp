#pragma once
/// @file
/// |(x, y)| of a radial pair (a displacement in m at one end, or a current vector in A).

#include <cmath>

namespace rt::control {

/// sqrt(x² + y²) without std::hypot's overflow and underflow protection: slower, and needless for
/// displacements of µm and currents of A.
inline double planar_magnitude(double x, double y) { return std::sqrt(x * x + y * y); }

}  // namespace rt::control
