#include "rt/twin/backup_bearing.hpp"

#include <algorithm>
#include <cmath>

namespace rt::twin {

RadialContact radial_contact(const Eigen::Vector2d& position, const Eigen::Vector2d& velocity, double omega,
                             const BackupBearingParameters& p) {
  RadialContact c;
  const double r = position.norm();
  const double penetration = r - p.radial_clearance_m;
  if (penetration <= 0.0 || r <= 0.0) return c;
  const Eigen::Vector2d n = position / r;
  const double penetration_rate = n.dot(velocity);
  c.normal_force_n = std::max(0.0, p.contact_stiffness_n_per_m * penetration + p.contact_damping_n_s_per_m * penetration_rate);
  const Eigen::Vector2d t(-n.y(), n.x());
  const double slip = t.dot(velocity) + omega * p.rotor_radius_m;
  const double friction = -p.friction_coefficient * c.normal_force_n * std::tanh(slip / p.friction_reference_speed_m_per_s);
  c.force_n = -c.normal_force_n * n + friction * t;
  c.torque_nm = p.rotor_radius_m * friction;
  c.touching = true;
  return c;
}

double axial_stop_force(double z, double zdot, double clearance, double k, double damping) {
  const double penetration = std::abs(z) - clearance;
  if (penetration <= 0.0) return 0.0;
  const double sign = z > 0.0 ? 1.0 : -1.0;
  return -sign * std::max(0.0, k * penetration + damping * zdot * sign);
}

}  // namespace rt::twin
