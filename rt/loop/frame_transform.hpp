#pragma once
/// @file
/// The coordinate transformation between the position controller (stationary xy frame) and the
/// levitation drives' current controllers (rotor dq frame), paper Fig. 7.
///
/// The twin (rt/twin, RigSimParameters::MotorParameters) produces the suspension force
///   F_x + j F_y = K_i · (i_d + j i_q) · e^{jθ_e},   θ_e = p·θ_m + θ_0,
/// so the loop applies the exact inverse to the controller's xy current demand:
///   i_d + j i_q = (i_x + j i_y) · e^{−jθ_e}
///   i_d =  cos θ_e · i_x + sin θ_e · i_y,   i_q = −sin θ_e · i_x + cos θ_e · i_y
/// and the forward rotation to report measured dq currents in xy. p = `pole_pairs`, θ_0 =
/// `offset_rad` (encoder zero vs. the winding's d axis; 0 in the twin).

#include <cmath>

namespace rt::loop {

struct LevitationFrame {
  int pole_pairs = 2;       ///< p: θ_e = p·θ_m + offset
  double offset_rad = 0.0;  ///< θ_0, rad
};

struct DqPair {
  double d = 0.0;
  double q = 0.0;
};
struct XyPair {
  double x = 0.0;
  double y = 0.0;
};

inline double electrical_angle(const LevitationFrame& f, double mechanical_rad) {
  return f.pole_pairs * mechanical_rad + f.offset_rad;
}

/// xy → dq: rotation by −θ_e.
inline DqPair xy_to_dq(XyPair xy, double electrical_rad) {
  const double c = std::cos(electrical_rad), s = std::sin(electrical_rad);
  return {c * xy.x + s * xy.y, -s * xy.x + c * xy.y};
}

/// dq → xy: rotation by +θ_e.
inline XyPair dq_to_xy(DqPair dq, double electrical_rad) {
  const double c = std::cos(electrical_rad), s = std::sin(electrical_rad);
  return {c * dq.d - s * dq.q, s * dq.d + c * dq.q};
}

}  // namespace rt::loop
