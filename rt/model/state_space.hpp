#pragma once
/// @file
/// Design-time state-space containers (dynamic Eigen, allocation allowed: design runs off the cycle).
///   continuous: ẋ = A x + B u, y = C x
///   discrete:   x(k+1) = Φ x(k) + Γ u(k), y(k) = C x(k), sample time T_s

#include <Eigen/Core>

namespace rt::model {

struct ContinuousStateSpace {
  Eigen::MatrixXd a;
  Eigen::MatrixXd b;
  Eigen::MatrixXd c;
};

struct DiscreteStateSpace {
  Eigen::MatrixXd phi;
  Eigen::MatrixXd gamma;
  Eigen::MatrixXd c;
  double sample_time_s = 0.0;
};

}  // namespace rt::model
