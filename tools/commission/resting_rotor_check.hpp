#pragma once
/// @file
/// Can this controller leave the backup bearings? While the rotor rests on them its position does not
/// respond to the current, so the estimator (14) and the state feedback (13) form a loop of their own:
/// with y held, x̂ settles to (I − Φ + LC)⁻¹(Γu + Ly) and the next demand is u' = G·u + const with
///   G = −K (I − Φ + L C)⁻¹ Γ     (4 × 4, the integrator aside: it moves u only slowly).
/// An eigenvalue of G above 1 is positive feedback through the estimator: the demand runs to the drive
/// limit in whatever direction the first transient took. Well above 1 the rotor stays on the bearing
/// (or is thrown onto the opposite one); just above 1 the integrator drags it off after a long
/// saturation, with a large overshoot. An LQR design has G ≈ −2.2 (each step corrects the last); the
/// paper's 16-fold pole with an observer 10× faster than it has G ≈ 3.9 (docs/paper.md, Fig. 9).
#include <complex>
#include <vector>

#include "rt/design/radial_design.hpp"

namespace commission {

struct RestingRotorCheck {
  std::vector<std::complex<double>> eigenvalues;  ///< of G
  double max_real = 0.0;                          ///< largest real part
  /// ρ(Φ − ΓK − LC): the controller's own dynamics with y held (unsaturated); > 1 = it runs away
  double controller_spectral_radius = 0.0;
  bool runs_away = false;                         ///< max_real > 1: the demand locks at the limit
};

RestingRotorCheck resting_rotor_check(const rt::design::RadialDesign& design);

}  // namespace commission
