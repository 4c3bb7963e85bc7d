#include "rt/ident/retune.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "rt/design/analysis.hpp"
#include "rt/design/design_error.hpp"
#include "rt/design/gain_set_conversion.hpp"
#include "rt/design/riccati.hpp"
#include "rt/model/discretisation.hpp"
#include "rt/model/rigid_rotor.hpp"

namespace rt::ident {

namespace {
double spectral_radius(const Eigen::VectorXcd& ev) { return ev.size() ? ev.cwiseAbs().maxCoeff() : 0.0; }
}  // namespace

std::vector<Matrix4cd> predicted_input_sensitivity(const rt::control::RadialGainSet& g,
                                                   const std::vector<Matrix4cd>& plant_loop,
                                                   const std::vector<double>& f_hz) {
  const int nc = g.n_states + 4;
  const auto controller = rt::design::controller_realisation(rt::design::controller_matrices(g));
  const Eigen::MatrixXd& ac = controller.a;
  const Eigen::MatrixXd& bc = controller.b;
  const Eigen::MatrixXd& cc = controller.c;
  std::vector<Matrix4cd> out;
  out.reserve(f_hz.size());
  for (std::size_t i = 0; i < f_hz.size(); ++i) {
    const std::complex<double> z = std::polar(1.0, 2.0 * std::numbers::pi * f_hz[i] * g.sample_time_s);
    const Eigen::MatrixXcd m = z * Eigen::MatrixXcd::Identity(nc, nc) - ac.cast<std::complex<double>>();
    const Matrix4cd h = z * cc.cast<std::complex<double>>() * m.partialPivLu().solve(bc.cast<std::complex<double>>());
    const Matrix4cd loop = h * plant_loop[i];
    out.push_back((Matrix4cd::Identity() - loop).inverse());
  }
  return out;
}

Eigen::MatrixXd gain_set_state_transform(const FlexibleModelParameters& p, int n) {
  const rt::model::RigidRotorModel rigid = rt::model::build_rigid_rotor(p.machine, 0.0);
  Eigen::MatrixXd t = Eigen::MatrixXd::Zero(n, n);
  t.block<4, 4>(0, 0).setIdentity();                  // i
  t.block<4, 4>(4, 4) = rigid.bearing_transform;      // q_b = T_b q
  t.block<4, 4>(8, 10) = rigid.bearing_transform;     // q̇_b = T_b q̇
  t.block<2, 2>(12, 8).setIdentity();                 // η
  t.block<2, 2>(14, 14).setIdentity();                // η̇
  for (int i = kFlexibleStates; i < n; ++i) t(i, i) = 1.0;   // delay stages
  return t;
}

RetuneResult retune_lqr(const FlexibleModelParameters& p, const RetuneRequest& req) {
  rt::design::validate_bryson_weights(req.max_output_deviation_m, req.max_input_a, req.integral_weight,
                                      req.integrator_gain_s);
  rt::design::require_positive("observer_input_noise_a", req.observer_input_noise_a);
  rt::design::require_positive("observer_sensor_noise_m", req.observer_sensor_noise_m);
  if (p.latency_cycles < 1) throw std::invalid_argument("latency_cycles = " + std::to_string(p.latency_cycles) + ": the loop has at least 1");
  RetuneResult r;
  FlexibleModelParameters gs = p;
  gs.latency_cycles = p.latency_cycles - 1;
  r.model = build_flexible_discrete(gs);
  const int n = static_cast<int>(r.model.phi.rows());
  if (n > rt::control::kMaxEstimatorStates)
    throw std::invalid_argument("latency_cycles = " + std::to_string(p.latency_cycles) + ": model too large for a gain set");
  const double mn = req.max_output_deviation_m, umax = req.max_input_a;
  const double wf = 2.0 * std::numbers::pi * p.bending_frequency_hz;
  const double phi_c = std::max({std::abs(p.shape_sensor[0]), std::abs(p.shape_sensor[1]), 1e-3});
  const double lever = std::max(p.machine.c_m, p.machine.d_m);
  // Scales that make every state O(1) for SB02OD (see rt/design/riccati.hpp).
  Eigen::VectorXd sx(n);
  sx.segment(0, 4).setConstant(umax);
  sx.segment(4, 2).setConstant(mn);
  sx.segment(6, 2).setConstant(mn / lever);
  sx.segment(8, 2).setConstant(mn / phi_c);
  sx.segment(10, 2).setConstant(mn * 300.0);
  sx.segment(12, 2).setConstant(mn / lever * 300.0);
  sx.segment(14, 2).setConstant(mn / phi_c * wf);
  for (int i = kFlexibleStates; i < n; ++i) sx(i) = umax;

  const rt::model::AugmentedSystem aug = rt::model::augment_with_integrators(r.model, req.integrator_gain_s);
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(n + 4, n + 4);
  q.topLeftCorner(n, n) = r.model.c.transpose() * r.model.c / (mn * mn);
  q.bottomRightCorner(4, 4) = req.integral_weight * Eigen::Matrix4d::Identity();
  const Eigen::MatrixXd rr = Eigen::Matrix4d::Identity() / (umax * umax);
  Eigen::VectorXd sxa(n + 4);
  sxa << sx, Eigen::Vector4d::Constant(mn * req.integrator_gain_s);
  const Eigen::VectorXd su = Eigen::Vector4d::Constant(umax);
  const rt::design::DareSolution lqr = rt::design::solve_dare(aug.phi_a, aug.gamma_a, q, rr, sxa, su);
  r.k = lqr.k.leftCols(n);
  r.k_i = lqr.k.rightCols(4);
  r.controller_poles = lqr.closed_loop_poles;
  r.controller_spectral_radius = lqr.spectral_radius;
  r.dare_relative_residual = lqr.relative_residual;

  const Eigen::MatrixXd& gam = r.model.gamma;
  Eigen::MatrixXd w = req.observer_input_noise_a * req.observer_input_noise_a * gam * gam.transpose();
  w += 1e-6 * sx.cwiseProduct(sx).asDiagonal().toDenseMatrix();
  const Eigen::MatrixXd v = req.observer_sensor_noise_m * req.observer_sensor_noise_m * Eigen::Matrix4d::Identity();
  // Dual problem: (D⁻¹ΦD)ᵀ = DΦᵀD⁻¹, so the dual states scale with D⁻¹ and the dual inputs with 1/m_n.
  const rt::design::DareSolution kal = rt::design::solve_dare(r.model.phi.transpose(), r.model.c.transpose(), w, v,
                                                              sx.cwiseInverse(), Eigen::Vector4d::Constant(1.0 / mn));
  r.l = kal.k.transpose();
  r.observer_poles = (r.model.phi - r.l * r.model.c).eigenvalues();
  r.observer_spectral_radius = spectral_radius(r.observer_poles);
  r.stable = r.controller_spectral_radius < 1.0 && r.observer_spectral_radius < 1.0;

  // The gain-set convention (rt/control/gain_set.hpp): the leading 12 states are those of the rigid
  // model (10), [i; q_b; q̇_b], so a bumpless switch from or to a rigid gain set carries physical
  // states. The flexible model's state [i; q; η; q̇; η̇; delays] (centre-of-mass coordinates) goes
  // there by the similarity x_gs = T·x with q_b = T_b·q, q̇_b = T_b·q̇, then η, η̇, delays;
  // Φ, Γ, C, K, L transform with it and the loop's behaviour stays the same.
  const Eigen::MatrixXd t = gain_set_state_transform(p, n);
  const Eigen::MatrixXd t_inv = t.inverse();
  r.model.phi = t * r.model.phi * t_inv;
  r.model.gamma = t * r.model.gamma;
  r.model.c = r.model.c * t_inv;
  r.k = r.k * t_inv;
  r.l = t * r.l;

  r.gains = rt::design::make_radial_gain_set(r.model.phi, r.model.gamma, r.model.c, r.k, r.k_i, r.l,
                                             r.model.sample_time_s, req.integrator_gain_s);
  const rt::control::RadialGainSet& g = r.gains;

  r.frequencies_hz = req.analysis_frequencies_hz;
  if (r.frequencies_hz.empty()) {
    const double f_top = 0.45 / r.model.sample_time_s;
    for (int i = 0; i < 200; ++i) r.frequencies_hz.push_back(std::pow(f_top, i / 199.0));
  }
  const std::vector<Matrix4cd> plant = flexible_frf(p, r.frequencies_hz);
  r.input_sensitivity = predicted_input_sensitivity(g, plant, r.frequencies_hz);
  for (std::size_t i = 0; i < r.frequencies_hz.size(); ++i)
    for (int j = 0; j < 4; ++j) {
      const double s = std::abs(r.input_sensitivity[i](j, j));
      if (s > r.sensitivity_peak(j)) {
        r.sensitivity_peak(j) = s;
        r.sensitivity_peak_hz(j) = r.frequencies_hz[i];
      }
    }
  r.worst_peak = r.sensitivity_peak.maxCoeff();
  r.limits = iso14839_3_sensitivity_limits();
  r.zone = r.stable ? classify(r.worst_peak, r.limits) : IsoZone::D;
  return r;
}

}  // namespace rt::ident
