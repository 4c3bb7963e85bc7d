#include "rt/model/discretisation.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

namespace rt::model {

DiscreteStateSpace discretise_zoh(const ContinuousStateSpace& continuous, double sample_time_s) {
  if (!std::isfinite(sample_time_s) || sample_time_s <= 0.0) {
    throw std::invalid_argument("sample_time_s = " + std::to_string(sample_time_s) + ": must be finite and > 0");
  }
  const Eigen::Index n = continuous.a.rows();
  const Eigen::Index m = continuous.b.cols();
  if (n == 0 || continuous.a.cols() != n) throw std::invalid_argument("A: must be square and non-empty");
  if (continuous.b.rows() != n) throw std::invalid_argument("B: must have as many rows as A");
  if (continuous.c.cols() != n) throw std::invalid_argument("C: must have as many columns as A");
  if (!continuous.a.allFinite() || !continuous.b.allFinite() || !continuous.c.allFinite()) {
    throw std::invalid_argument("A, B, C: must be finite");
  }
  // expm([A B; 0 0] T_s) = [Φ Γ; 0 I]: exact for a piecewise-constant input.
  Eigen::MatrixXd block = Eigen::MatrixXd::Zero(n + m, n + m);
  block.topLeftCorner(n, n) = continuous.a * sample_time_s;
  block.topRightCorner(n, m) = continuous.b * sample_time_s;
  const Eigen::MatrixXd exponential = block.exp();
  DiscreteStateSpace discrete;
  discrete.phi = exponential.topLeftCorner(n, n);
  discrete.gamma = exponential.topRightCorner(n, m);
  discrete.c = continuous.c;
  discrete.sample_time_s = sample_time_s;
  return discrete;
}

AugmentedSystem augment_with_integrators(const DiscreteStateSpace& discrete, double integrator_gain_s) {
  if (!std::isfinite(integrator_gain_s) || integrator_gain_s <= 0.0) {
    throw std::invalid_argument("integrator_gain_s = " + std::to_string(integrator_gain_s) +
                                ": must be finite and > 0");
  }
  const Eigen::Index n = discrete.phi.rows();
  const Eigen::Index m = discrete.gamma.cols();
  const Eigen::Index p = discrete.c.rows();
  if (discrete.phi.cols() != n || discrete.gamma.rows() != n || discrete.c.cols() != n) {
    throw std::invalid_argument("Phi, Gamma, C: sizes do not agree");
  }
  AugmentedSystem augmented;
  augmented.integrator_gain_s = integrator_gain_s;
  augmented.phi_a = Eigen::MatrixXd::Zero(n + p, n + p);
  augmented.phi_a.topLeftCorner(n, n) = discrete.phi;
  augmented.phi_a.bottomLeftCorner(p, n) = integrator_gain_s * discrete.c;
  augmented.phi_a.bottomRightCorner(p, p).setIdentity();
  augmented.gamma_a = Eigen::MatrixXd::Zero(n + p, m);
  augmented.gamma_a.topRows(n) = discrete.gamma;
  augmented.reference = Eigen::MatrixXd::Zero(n + p, p);
  augmented.reference.bottomRows(p) = -integrator_gain_s * Eigen::MatrixXd::Identity(p, p);
  return augmented;
}

}  // namespace rt::model
