#include "tools/commission/resting_rotor_check.hpp"

#include <Eigen/Dense>
#include <algorithm>

namespace commission {

RestingRotorCheck resting_rotor_check(const rt::design::RadialDesign& design) {
  const auto& d = design.discrete;
  const Eigen::Index n = d.phi.rows();
  const Eigen::MatrixXd held = Eigen::MatrixXd::Identity(n, n) - d.phi + design.l * d.c;
  const Eigen::MatrixXd g = -design.k * held.partialPivLu().solve(d.gamma);
  RestingRotorCheck out;
  const Eigen::VectorXcd eig = g.eigenvalues();
  out.max_real = -INFINITY;
  for (Eigen::Index i = 0; i < eig.size(); ++i) {
    out.eigenvalues.push_back(eig(i));
    out.max_real = std::max(out.max_real, eig(i).real());
  }
  const Eigen::MatrixXd own = d.phi - d.gamma * design.k - design.l * d.c;
  out.controller_spectral_radius = own.eigenvalues().cwiseAbs().maxCoeff();
  out.runs_away = out.max_real > 1.0;
  return out;
}

}  // namespace commission
