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

struct ControllerRealisation {
  Eigen::MatrixXd a, b, c;
};

ControllerRealisation controller_realisation(const RadialDesign& d) {
  const Eigen::Index n = d.discrete.phi.rows();
  const Eigen::Index p = d.discrete.c.rows();
  ControllerRealisation r;
  r.a = Eigen::MatrixXd::Zero(n + p, n + p);
  r.a.topLeftCorner(n, n) = d.discrete.phi - d.discrete.gamma * d.k - d.l * d.discrete.c;
  r.a.topRightCorner(n, p) = -d.discrete.gamma * d.k_i;
  r.a.bottomRightCorner(p, p).setIdentity();
  r.b = Eigen::MatrixXd::Zero(n + p, p);
  r.b.topRows(n) = d.l;
  r.b.bottomRows(p) = d.request.integrator_gain_s * Eigen::MatrixXd::Identity(p, p);
  r.c.resize(d.k.rows(), n + p);
  r.c << -d.k, -d.k_i;
  return r;
}

}  // namespace

ClosedLoopAnalysis analyse_closed_loop(const RadialDesign& d) {
  const Eigen::Index n = d.discrete.phi.rows();
  const Eigen::Index p = d.discrete.c.rows();
  const Eigen::MatrixXd& phi = d.discrete.phi;
  const Eigen::MatrixXd& gamma = d.discrete.gamma;
  const Eigen::MatrixXd& c = d.discrete.c;
  const double g = d.request.integrator_gain_s;
  // x(k+1)  = Φx − ΓK x̂ − ΓK_I x_I
  // x̂(k+1) = LC x + (Φ − ΓK − LC) x̂ − ΓK_I x_I
  // x_I(k+1) = g C x + x_I
  ClosedLoopAnalysis analysis;
  Eigen::MatrixXd& m = analysis.closed_loop_matrix;
  m = Eigen::MatrixXd::Zero(2 * n + p, 2 * n + p);
  m.block(0, 0, n, n) = phi;
  m.block(0, n, n, n) = -gamma * d.k;
  m.block(0, 2 * n, n, p) = -gamma * d.k_i;
  m.block(n, 0, n, n) = d.l * c;
  m.block(n, n, n, n) = phi - gamma * d.k - d.l * c;
  m.block(n, 2 * n, n, p) = -gamma * d.k_i;
  m.block(2 * n, 0, p, n) = g * c;
  m.block(2 * n, 2 * n, p, p).setIdentity();
  analysis.poles = m.eigenvalues();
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
  const ControllerRealisation controller = controller_realisation(d);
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
