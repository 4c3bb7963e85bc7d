#include "rt/control/radial_controller.hpp"
#include "rt/control/planar_magnitude.hpp"

#include <cmath>

#include <Eigen/LU>

namespace rt::control {

namespace {
template <typename M>
bool all_finite(const M& m) {
  return m.allFinite();
}

/// x̂ ← Φx̂ + Γ·applied + L·innovation, returns −K x̂ (the state-feedback part of u), with the
/// matrices viewed at compile-time size N (Eigen::Dynamic: run-time n). Coefficient-based (lazy)
/// products throughout: at these sizes Eigen's default product dispatches to its general GEMV
/// kernel, whose set-up costs more than the arithmetic (callgrind; docs/realtime.md, "Benchmarks").
template <int N>
RadialVector predict(const RadialGainSet& g, BoundedVector& x_hat, BoundedVector& scratch, const RadialVector& applied,
                     const RadialVector& innovation) {
  const int n = g.n_states;
  const Eigen::Map<const Eigen::Matrix<double, N, N>> phi(g.phi.data(), n, n);
  const Eigen::Map<const Eigen::Matrix<double, N, kRadialInputs>> gamma(g.gamma.data(), n, kRadialInputs);
  const Eigen::Map<const Eigen::Matrix<double, N, kRadialOutputs>> l(g.l.data(), n, kRadialOutputs);
  const Eigen::Map<const Eigen::Matrix<double, kRadialInputs, N>> k(g.k.data(), kRadialInputs, n);
  Eigen::Map<Eigen::Matrix<double, N, 1>> next(scratch.data(), n);
  Eigen::Map<Eigen::Matrix<double, N, 1>> state(x_hat.data(), n);
  next.noalias() = phi.lazyProduct(state);
  next.noalias() += gamma.lazyProduct(applied);
  next.noalias() += l.lazyProduct(innovation);
  state = next;
  return -k.lazyProduct(state);
}

/// The rigid 4-DOF model of step II has 12 states; other sizes (flexible models) use run-time sizes.
constexpr int kRigidStates = 12;

/// Limits each end's (i_x, i_y) magnitude to `limit_a`, keeping its direction; true if it limited.
[[gnu::always_inline]] inline bool saturate(RadialVector& u, double limit_a) {
  bool saturated = false;
  for (int end = 0; end < 2; ++end) {
    const double ix = u(2 * end), iy = u(2 * end + 1);
    const double mag = planar_magnitude(ix, iy);
    if (mag > limit_a && mag > 0.0) {
      const double scale = limit_a / mag;
      u(2 * end) = ix * scale;
      u(2 * end + 1) = iy * scale;
      saturated = true;
    }
  }
  return saturated;
}
}  // namespace

GainCheck validate(const RadialGainSet& g) {
  const int n = g.n_states;
  if (n < 1 || n > kMaxEstimatorStates) return {false, "n_states out of range [1, 24]"};
  if (!(g.sample_time_s > 0.0) || !std::isfinite(g.sample_time_s)) return {false, "sample_time_s must be > 0"};
  if (!std::isfinite(g.integrator_gain_s)) return {false, "integrator_gain_s not finite"};
  if (g.phi.rows() != n || g.phi.cols() != n) return {false, "phi must be n_states x n_states"};
  if (g.gamma.rows() != n || g.gamma.cols() != kRadialInputs) return {false, "gamma must be n_states x 4"};
  if (g.c.rows() != kRadialOutputs || g.c.cols() != n) return {false, "c must be 4 x n_states"};
  if (g.k.rows() != kRadialInputs || g.k.cols() != n) return {false, "k must be 4 x n_states"};
  if (g.l.rows() != n || g.l.cols() != kRadialOutputs) return {false, "l must be n_states x 4"};
  if (!all_finite(g.phi)) return {false, "phi not finite"};
  if (!all_finite(g.gamma)) return {false, "gamma not finite"};
  if (!all_finite(g.c)) return {false, "c not finite"};
  if (!all_finite(g.k)) return {false, "k not finite"};
  if (!all_finite(g.k_i)) return {false, "k_i not finite"};
  if (!all_finite(g.l)) return {false, "l not finite"};
  return {true, nullptr};
}

GainCheck RadialController::load(const RadialGainSet& gains) {
  const GainCheck check = validate(gains);
  if (!check.ok) return check;
  gains_ = gains;
  reset();
  return check;
}

void RadialController::reset() {
  x_hat_.setZero(gains_.n_states);
  scratch_.setZero(gains_.n_states);
  x_i_.setZero();
  u_.setZero();
  saturated_ = false;
}

void RadialController::initialise_from_measurement(const RadialVector& y_m) {
  reset();
  if (!loaded()) return;
  const Eigen::Matrix<double, kRadialOutputs, kRadialOutputs> cct = gains_.c * gains_.c.transpose();
  Eigen::FullPivLU<Eigen::Matrix<double, kRadialOutputs, kRadialOutputs>> lu(cct);
  if (!lu.isInvertible()) return;
  const RadialVector w = lu.solve(y_m);
  x_hat_.noalias() = gains_.c.transpose() * w;
  if (!x_hat_.allFinite()) x_hat_.setZero(gains_.n_states);
}

GainCheck RadialController::switch_gains(const RadialGainSet& gains) {
  const GainCheck check = validate(gains);
  if (!check.ok) return check;
  if (!loaded()) return load(gains);
  const int n_new = gains.n_states;
  const int n_keep = std::min(n_new, gains_.n_states);
  scratch_.setZero(n_new);
  scratch_.head(n_keep) = x_hat_.head(n_keep);
  // Solve K_I,new x_I = -u - K_new x̂ (bumpless); if K_I is singular keep the old integrator.
  Eigen::FullPivLU<Eigen::Matrix<double, kRadialInputs, kRadialOutputs>> lu(gains.k_i);
  RadialVector new_xi = x_i_;
  if (lu.isInvertible()) {
    const RadialVector rhs = -u_ - gains.k * scratch_;
    new_xi = lu.solve(rhs);
    if (!new_xi.allFinite()) new_xi = x_i_;
  }
  gains_ = gains;
  x_hat_ = scratch_;
  x_i_ = new_xi;
  return check;
}

const RadialVector& RadialController::update(const RadialVector& y_m, const RadialVector& r_m,
                                             const RadialVector& applied_a) {
  return step(&y_m, r_m, applied_a);
}

const RadialVector& RadialController::predict_without_measurement(const RadialVector& applied_a) {
  return step(nullptr, RadialVector::Zero(), applied_a);
}

// One body for both, so the estimator's products are instantiated (and inlined) once.
const RadialVector& RadialController::step(const RadialVector* y_m, const RadialVector& r_m,
                                           const RadialVector& applied_a) {
  if (!loaded()) {
    u_.setZero();
    return u_;
  }
  RadialVector innovation = RadialVector::Zero();
  if (y_m != nullptr) {
    innovation = *y_m - gains_.c.lazyProduct(x_hat_);
    // Directional conditional integration: while an end is saturated, integrate only if the change
    // the integrator makes to the output, Δu = −K_I·g·(y − r), does not push that end further into
    // its limit.
    const RadialVector dxi = gains_.integrator_gain_s * (*y_m - r_m);
    bool hold = false;
    if (saturated_) {
      const RadialVector du = -(gains_.k_i * dxi);
      for (int end = 0; end < 2; ++end) {
        const bool end_saturated =
            planar_magnitude(u_(2 * end), u_(2 * end + 1)) >= current_limit_a_ * (1.0 - 1e-12);
        if (end_saturated && du(2 * end) * u_(2 * end) + du(2 * end + 1) * u_(2 * end + 1) > 0.0) hold = true;
      }
    }
    if (!hold) x_i_ += dxi;
  }
  const RadialVector feedback = gains_.n_states == kRigidStates
                                    ? predict<kRigidStates>(gains_, x_hat_, scratch_, applied_a, innovation)
                                    : predict<Eigen::Dynamic>(gains_, x_hat_, scratch_, applied_a, innovation);
  u_ = feedback - gains_.k_i * x_i_;
  saturated_ = saturate(u_, current_limit_a_);
  return u_;
}

bool RadialController::finite() const { return x_hat_.allFinite() && x_i_.allFinite() && u_.allFinite(); }

}  // namespace rt::control
