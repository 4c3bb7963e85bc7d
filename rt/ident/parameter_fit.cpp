#include "rt/ident/parameter_fit.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace rt::ident {

namespace {

constexpr int kParams = 12;
using Theta = Eigen::Matrix<double, kParams, 1>;

Theta to_theta(const FlexibleModelParameters& p) {
  Theta t;
  t << std::log(p.position_stiffness_n_per_m[0]), std::log(p.position_stiffness_n_per_m[1]),
      std::log(p.current_stiffness_n_per_a[0]), std::log(p.current_stiffness_n_per_a[1]), std::log(p.bending_frequency_hz),
      std::log(p.bending_damping_ratio), p.shape_bearing[0], p.shape_bearing[1], p.shape_sensor[0], p.shape_sensor[1],
      std::log(p.actuator_bandwidth_rad_s), p.actuator_delay_s * 1e5;
  return t;
}

FlexibleModelParameters from_theta(const Theta& t, const FlexibleModelParameters& base) {
  FlexibleModelParameters p = base;
  p.position_stiffness_n_per_m = {std::exp(t(0)), std::exp(t(1))};
  p.current_stiffness_n_per_a = {std::exp(t(2)), std::exp(t(3))};
  p.bending_frequency_hz = std::exp(t(4));
  p.bending_damping_ratio = std::min(0.5, std::exp(t(5)));
  p.shape_bearing = {t(6), t(7)};
  p.shape_sensor = {t(8), t(9)};
  p.actuator_bandwidth_rad_s = std::exp(t(10));
  p.actuator_delay_s = std::clamp(t(11) * 1e-5, 0.0, base.machine.sample_time_s);
  return p;
}

struct Problem {
  std::vector<double> f;
  std::vector<Matrix4cd> g;
  std::vector<Eigen::Matrix4d> w;
  std::vector<std::array<int, 2>> elements;
  FlexibleModelParameters base;
  std::array<double, 2> gauge{};
  double gauge_weight = 0.0;
  bool fit_bw = true;
  Theta theta0;

  int size() const { return static_cast<int>(2 * f.size() * elements.size() + 2); }

  Eigen::VectorXd residual(const Theta& t) const {
    Eigen::VectorXd r(size());
    Theta tt = t;
    if (!fit_bw) {
      tt(10) = theta0(10);
      tt(11) = theta0(11);
    }
    const auto model = flexible_frf(from_theta(tt, base), f);
    int k = 0;
    for (std::size_t n = 0; n < f.size(); ++n)
      for (const auto& e : elements) {
        const std::complex<double> d = std::log(model[n](e[0], e[1]) / g[n](e[0], e[1]));
        const double wt = w[n](e[0], e[1]);
        r(k++) = wt * d.real();
        r(k++) = wt * d.imag();
      }
    r(k++) = gauge_weight * (t(6) - gauge[0]) / std::abs(gauge[0]);
    r(k++) = gauge_weight * (t(7) - gauge[1]) / std::abs(gauge[1]);
    return r;
  }
};

}  // namespace

FitResult fit_model(const std::vector<FrfPoint>& frf, const FlexibleModelParameters& initial, const FitOptions& o) {
  if (!(o.band_low_hz > 0.0) || !(o.band_high_hz > o.band_low_hz))
    throw std::invalid_argument("band_low_hz = " + std::to_string(o.band_low_hz) + ": need 0 < band_low_hz < band_high_hz");
  if (!(o.significance > 0.0 && o.significance < 1.0))
    throw std::invalid_argument("significance = " + std::to_string(o.significance) + ": must be in (0, 1)");
  if (!(o.weight_floor > 0.0)) throw std::invalid_argument("weight_floor = " + std::to_string(o.weight_floor) + ": must be > 0");
  if (o.max_iterations < 1) throw std::invalid_argument("max_iterations = " + std::to_string(o.max_iterations) + ": must be >= 1");
  (void)build_flexible_continuous(initial);  // validates the starting model

  Problem pr;
  pr.base = initial;
  pr.fit_bw = o.fit_actuator_bandwidth;
  pr.gauge = initial.shape_bearing;
  if (pr.gauge[0] == 0.0 || pr.gauge[1] == 0.0) throw std::invalid_argument("shape_bearing = 0: the initial mode shape must be non-zero");
  pr.gauge_weight = o.shape_gauge_weight;
  for (const FrfPoint& p : frf) {
    if (p.frequency_hz < o.band_low_hz || p.frequency_hz > o.band_high_hz) continue;
    pr.f.push_back(p.frequency_hz);
    pr.g.push_back(p.plant);
    pr.w.push_back((p.relative_std.array() + o.weight_floor).inverse().matrix());
  }
  if (pr.f.empty()) throw std::invalid_argument("band_low_hz = " + std::to_string(o.band_low_hz) + ": no FRF point in the band");
  // significant elements by median magnitude
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      std::vector<double> ratio;
      for (const auto& g : pr.g) ratio.push_back(std::abs(g(i, j)) / std::abs(g(i, i)));
      std::nth_element(ratio.begin(), ratio.begin() + static_cast<long>(ratio.size() / 2), ratio.end());
      if (i == j || ratio[ratio.size() / 2] >= o.significance) pr.elements.push_back({i, j});
    }

  FitResult res;
  res.initial = initial;
  res.elements = pr.elements;
  res.points = static_cast<int>(pr.f.size());
  Theta t = to_theta(initial);
  pr.theta0 = t;
  Eigen::VectorXd r = pr.residual(t);
  double cost = r.squaredNorm();
  res.initial_rms = std::sqrt(cost / r.size());
  double lambda = 1e-3, nu = 2.0;
  for (int it = 0; it < o.max_iterations; ++it) {
    res.iterations = it + 1;
    Eigen::MatrixXd jac(r.size(), kParams);
    for (int p = 0; p < kParams; ++p) {
      Theta tp = t;
      const double h = 1e-6 * std::max(1.0, std::abs(t(p)));
      tp(p) += h;
      jac.col(p) = (pr.residual(tp) - r) / h;
    }
    if (!o.fit_actuator_bandwidth) {
      jac.col(10).setZero();
      jac.col(11).setZero();
    }
    const Eigen::MatrixXd jtj = jac.transpose() * jac;
    const Eigen::VectorXd jtr = jac.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 20 && !improved; ++tries) {
      Eigen::MatrixXd a = jtj;
      for (int p = 0; p < kParams; ++p) a(p, p) += lambda * std::max(jtj(p, p), 1e-12);
      const Theta step = -a.ldlt().solve(jtr);
      const Theta tn = t + step;
      const Eigen::VectorXd rn = pr.residual(tn);
      const double cn = rn.squaredNorm();
      if (std::isfinite(cn) && cn < cost) {
        const double rel = (cost - cn) / cost;
        t = tn;
        r = rn;
        cost = cn;
        lambda = std::max(lambda / 3.0, 1e-12);
        nu = 2.0;
        improved = true;
        if (rel < o.tolerance) res.converged = true;
      } else {
        lambda *= nu;
        nu *= 2.0;
      }
    }
    if (!improved) {
      res.converged = true;  // no descent direction left at this damping: a (local) minimum
      break;
    }
    if (res.converged) break;
  }
  if (!o.fit_actuator_bandwidth) {
    t(10) = pr.theta0(10);
    t(11) = pr.theta0(11);
  }
  res.model = from_theta(t, initial);
  res.final_rms = std::sqrt(cost / r.size());
  // unweighted errors
  const auto model = flexible_frf(res.model, pr.f);
  double sum = 0.0;
  int count = 0;
  for (std::size_t n = 0; n < pr.f.size(); ++n)
    for (const auto& e : pr.elements) {
      const std::complex<double> d = std::log(model[n](e[0], e[1]) / pr.g[n](e[0], e[1]));
      sum += std::norm(d);
      ++count;
      res.max_magnitude_error_db = std::max(res.max_magnitude_error_db, std::abs(d.real()) * 20.0 / std::log(10.0));
      res.max_phase_error_deg = std::max(res.max_phase_error_deg, std::abs(d.imag()) * 180.0 / std::numbers::pi);
    }
  res.rms_log_error = std::sqrt(sum / std::max(1, count));
  const auto& m = res.model;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      if ((i % 2) != (j % 2)) continue;  // x and y planes do not couple at standstill
      res.modal_gain(i, j) = m.shape_sensor[i / 2] * m.current_stiffness_n_per_a[j / 2] * m.shape_bearing[j / 2];
    }
  return res;
}

}  // namespace rt::ident
