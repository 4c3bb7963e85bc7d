#include "rt/design/analysis.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <numbers>

#include "rt/design/design_error.hpp"

namespace rt::design {
namespace {

using Complex = std::complex<double>;

Eigen::MatrixXcd resolvent_product(const Eigen::MatrixXd& c, const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                   Complex s) {
  const Eigen::Index n = a.rows();
  const Eigen::MatrixXcd shifted = s * Eigen::MatrixXcd::Identity(n, n) - a.cast<Complex>();
  return c.cast<Complex>() * shifted.partialPivLu().solve(b.cast<Complex>());
}

}  // namespace

ControllerMatrices controller_matrices(const RadialDesign& d) {
  return {d.discrete.phi, d.discrete.gamma, d.discrete.c, d.k, d.k_i, d.l, d.request.integrator_gain_s};
}

ControllerMatrices controller_matrices(const rt::control::RadialGainSet& g) {
  return {g.phi, g.gamma, g.c, g.k, g.k_i, g.l, g.integrator_gain_s};
}

ControllerRealisation controller_realisation(const ControllerMatrices& g) {
  const Eigen::Index n = g.phi.rows();
  const Eigen::Index p = g.c.rows();
  ControllerRealisation r;
  r.a = Eigen::MatrixXd::Zero(n + p, n + p);
  r.a.topLeftCorner(n, n) = g.phi - g.gamma * g.k - g.l * g.c;
  r.a.topRightCorner(n, p) = -g.gamma * g.k_i;
  r.a.bottomRightCorner(p, p).setIdentity();
  r.b = Eigen::MatrixXd::Zero(n + p, p);
  r.b.topRows(n) = g.l;
  r.b.bottomRows(p) = g.integrator_gain_s * Eigen::MatrixXd::Identity(p, p);
  r.c.resize(g.k.rows(), n + p);
  r.c << -g.k, -g.k_i;
  return r;
}

Eigen::MatrixXd closed_loop_matrix(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma, const Eigen::MatrixXd& c,
                                   const ControllerMatrices& g) {
  const Eigen::Index n = phi.rows(), m = gamma.cols(), p = c.rows(), ng = g.phi.rows();
  const bool fits = phi.cols() == n && gamma.rows() == n && c.cols() == n && g.phi.cols() == ng &&
                    g.gamma.rows() == ng && g.gamma.cols() == m && g.c.rows() == p && g.c.cols() == ng &&
                    g.k.rows() == m && g.k.cols() == ng && g.k_i.rows() == m && g.k_i.cols() == p &&
                    g.l.rows() == ng && g.l.cols() == p;
  if (!fits) {
    throw DesignError(DesignErrorCode::dimension_mismatch, "controller",
                      "a " + std::to_string(ng) + "-state controller does not fit a plant with " + std::to_string(n) +
                          " states, " + std::to_string(m) + " inputs and " + std::to_string(p) + " outputs");
  }
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n + ng + p, n + ng + p);
  a.block(0, 0, n, n) = phi;
  a.block(0, n, n, ng) = -gamma * g.k;
  a.block(0, n + ng, n, p) = -gamma * g.k_i;
  a.block(n, 0, ng, n) = g.l * c;
  a.block(n, n, ng, ng) = g.phi - g.gamma * g.k - g.l * g.c;
  a.block(n, n + ng, ng, p) = -g.gamma * g.k_i;
  a.block(n + ng, 0, p, n) = g.integrator_gain_s * c;
  a.block(n + ng, n + ng, p, p).setIdentity();
  return a;
}

ClosedLoopAnalysis analyse_closed_loop(const RadialDesign& d) {
  ClosedLoopAnalysis analysis;
  analysis.closed_loop_matrix = closed_loop_matrix(d.discrete.phi, d.discrete.gamma, d.discrete.c, controller_matrices(d));
  analysis.poles = analysis.closed_loop_matrix.eigenvalues();
  analysis.spectral_radius = analysis.poles.cwiseAbs().maxCoeff();
  analysis.stable = analysis.spectral_radius < 1.0;
  return analysis;
}

std::vector<FrequencyResponsePoint> frequency_responses(const RadialDesign& d, const std::vector<double>& frequencies_hz) {
  const double nyquist_hz = 0.5 / d.sample_time_s;
  for (std::size_t i = 0; i < frequencies_hz.size(); ++i) {
    const double f = frequencies_hz[i];
    if (!std::isfinite(f) || f <= 0.0 || f >= nyquist_hz) {
      throw DesignError(DesignErrorCode::invalid_input, "frequencies_hz[" + std::to_string(i) + "]",
                        "= " + std::to_string(f) + ": must lie in (0, " + std::to_string(nyquist_hz) + ") Hz");
    }
  }
  const ControllerRealisation controller = controller_realisation(controller_matrices(d));
  const Eigen::Index p = d.discrete.c.rows();
  const Eigen::MatrixXcd identity = Eigen::MatrixXcd::Identity(p, p);
  std::vector<FrequencyResponsePoint> points;
  points.reserve(frequencies_hz.size());
  for (const double f : frequencies_hz) {
    const double omega = 2.0 * std::numbers::pi * f;
    const Complex z = std::exp(Complex(0.0, omega * d.sample_time_s));
    FrequencyResponsePoint point;
    point.frequency_hz = f;
    point.plant_discrete = resolvent_product(d.discrete.c, d.discrete.phi, d.discrete.gamma, z);
    point.plant_continuous = resolvent_product(d.continuous.c, d.continuous.a, d.continuous.b, Complex(0.0, omega));
    point.controller = -resolvent_product(controller.c, controller.a, controller.b, z);
    point.sensitivity = (identity + point.plant_discrete * point.controller).partialPivLu().inverse();
    point.complementary_sensitivity = identity - point.sensitivity;
    point.input_sensitivity = (identity + point.controller * point.plant_discrete).partialPivLu().inverse();
    points.push_back(std::move(point));
  }
  return points;
}

double peak_sensitivity(const std::vector<FrequencyResponsePoint>& points) {
  double peak = 0.0;
  for (const auto& point : points) {
    peak = std::max(peak, Eigen::JacobiSVD<Eigen::MatrixXcd>(point.sensitivity).singularValues()(0));
  }
  return peak;
}

}  // namespace rt::design
