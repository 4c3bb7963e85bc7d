// The resting-rotor check against the controller equations (13)-(14) iterated in time with the
// rotor held still: the quasi-static current gain column by column, and the growth rate of the
// controller's own dynamics.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rt/design/radial_design.hpp"
#include "tools/commission/resting_rotor_check.hpp"

namespace {

rt::design::RadialDesign design(rt::design::DesignMethod method, double observer_factor) {
  const rt::model::MachineParameters m{};
  rt::design::RadialDesignRequest r = rt::design::default_request(m, method);
  if (observer_factor > 0) {
    r.observer_method = rt::design::ObserverMethod::pole_placement;
    r.observer_factor = observer_factor;
  }
  return rt::design::design_radial(m, r);
}

/// u' for a held demand u and held y = 0: run the estimator x̂(k+1) = Φx̂ + Γu + L(0 − Cx̂) until it settles.
Eigen::MatrixXd simulated_gain(const rt::design::RadialDesign& d) {
  const auto& s = d.discrete;
  Eigen::MatrixXd g(4, 4);
  for (int j = 0; j < 4; ++j) {
    Eigen::VectorXd u = Eigen::VectorXd::Unit(4, j), x = Eigen::VectorXd::Zero(s.phi.rows());
    for (int k = 0; k < 400000; ++k) {
      const Eigen::VectorXd next = s.phi * x + s.gamma * u - d.l * (s.c * x);
      const bool settled = (next - x).norm() <= 1e-13 * std::max(1.0, next.norm());
      x = next;
      if (settled) break;
    }
    g.col(j) = -d.k * x;
  }
  return g;
}

/// Growth per cycle of x̂(k+1) = (Φ − ΓK − LC)x̂ (u = −Kx̂, y held): the mean log growth of the last
/// 40 000 of 80 000 cycles (a dominant complex pair makes the norm oscillate within shorter windows).
double simulated_growth(const rt::design::RadialDesign& d) {
  const auto& s = d.discrete;
  const Eigen::MatrixXd a = s.phi - s.gamma * d.k - d.l * s.c;
  Eigen::VectorXd x = Eigen::VectorXd::Ones(a.rows());
  double log_growth = 0.0;
  for (int block = 0; block < 80; ++block) {
    for (int k = 0; k < 1000; ++k) x = a * x;
    if (block >= 40) log_growth += std::log(x.norm());
    x /= x.norm();
  }
  return std::exp(log_growth / 40000.0);
}

double largest_real_eigenvalue(const Eigen::MatrixXd& g) { return g.eigenvalues().real().maxCoeff(); }

}  // namespace

TEST(RestingRotorCheck, LqrCorrectsItselfWhileThePapersPolePlacementWithA10xObserverRunsAway) {
  const auto lqr = design(rt::design::DesignMethod::lqr, 0.0);
  const auto paper = design(rt::design::DesignMethod::pole_placement, 10.0);
  for (const auto* d : {&lqr, &paper}) {
    const commission::RestingRotorCheck check = commission::resting_rotor_check(*d);
    const Eigen::MatrixXd g = simulated_gain(*d);
    std::printf("G max real %.6f (simulated %.6f), controller rho %.6f (simulated %.6f)\n", check.max_real,
                largest_real_eigenvalue(g), check.controller_spectral_radius, simulated_growth(*d));
    EXPECT_NEAR(check.max_real, largest_real_eigenvalue(g), 1e-6 * std::abs(check.max_real));
    // The paper's design has a defective (Jordan) eigenvalue of multiplicity up to 16: its powers grow
    // as k^(m−1)·ρ^k, which biases the measured rate by up to (m − 1)·ln 2 / 40 000 = 2.6e-4 (measured
    // 2.3e-4); the LQR's rate agrees to 3e-5.
    EXPECT_NEAR(check.controller_spectral_radius, simulated_growth(*d), 3e-4);
  }
  EXPECT_FALSE(commission::resting_rotor_check(lqr).runs_away);
  EXPECT_LT(commission::resting_rotor_check(lqr).max_real, 0.0) << "each step corrects the last";
  EXPECT_TRUE(commission::resting_rotor_check(paper).runs_away);
  EXPECT_GT(commission::resting_rotor_check(paper).controller_spectral_radius, 1.0);
}
