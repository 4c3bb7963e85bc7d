// The whole radial chain: Octave LQR case end to end, the paper's pole-placement choice, gain sets.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "tests/support/reference_cases.hpp"
#include "rt/design/design_error.hpp"
#include "rt/design/gain_set_conversion.hpp"
#include "rt/design/radial_design.hpp"
#include "rt/design/riccati.hpp"

namespace {

using rt::design::DesignErrorCode;
using rt::design::DesignMethod;
using rt::model::MachineParameters;

TEST(RadialDesign, LqrReproducesTheOctaveReference) {
  const MachineParameters p;
  auto request = rt::design::default_request(p, DesignMethod::lqr);
  request.integral_weight = 1e6;
  request.integrator_gain_s = 1.0;
  request.observer_method = rt::design::ObserverMethod::pole_placement;  // the paper's factor observer
  const auto design = rt::design::design_radial(p, request);
  const auto ref = test_support::reference_case("lqr_bryson_table1");
  const Eigen::MatrixXd k_ref = test_support::matrix(ref["expected"]["K_full"]);
  Eigen::MatrixXd k_full(4, 16);
  k_full << design.k, design.k_i;
  EXPECT_LT((k_full - k_ref).norm() / k_ref.norm(), 1e-6);
  const Eigen::MatrixXd q_ref = test_support::matrix(ref["inputs"]["Q"]);
  EXPECT_LT((design.q - q_ref).norm() / q_ref.norm(), 1e-12);
  EXPECT_LT((design.r - test_support::matrix(ref["inputs"]["R"])).norm(), 1e-15);
  EXPECT_LT(design.dare_relative_residual, 1e-10);
  EXPECT_LT(design.spectral_radius, 1.0);
  EXPECT_LT(design.observer_spectral_radius, design.spectral_radius);
  // Observer poles are the 12 fastest closed-loop poles raised to the 10th power.
  EXPECT_LT(design.observer_max_pole_error, 1e-6);
  for (const auto& pole : design.requested_observer_poles) EXPECT_LT(std::abs(pole), std::pow(0.98, 10) + 1e-9);
}

TEST(RadialDesign, PaperInitialPolePlacement) {
  const MachineParameters p;
  auto request = rt::design::default_request(p, DesignMethod::pole_placement);
  request.observer_method = rt::design::ObserverMethod::pole_placement;  // the paper's factor observer
  const auto design = rt::design::design_radial(p, request);
  const double pole = std::exp(-std::sqrt(p.position_stiffness_n_per_m / p.mass_kg) * p.sample_time_s);
  EXPECT_NEAR(pole, 0.98806, 1e-5);
  ASSERT_EQ(design.request.requested_poles.size(), 16u);
  EXPECT_EQ(design.placement_method_used, rt::design::PlacementMethod::schur);
  // A 16-fold pole is only defined to ~ε^(1/k) (Jordan chains of length k ≥ 4 with 4 inputs):
  // the mean of the poles (trace/16) is well conditioned and must match tightly, each pole loosely.
  Eigen::MatrixXd k_full(4, 16);
  k_full << design.k, design.k_i;
  const Eigen::MatrixXd closed = design.phi_a - design.gamma_a * k_full;
  EXPECT_NEAR(closed.trace() / 16.0, pole, 1e-8);
  for (Eigen::Index i = 0; i < design.closed_loop_poles.size(); ++i) {
    EXPECT_LT(std::abs(design.closed_loop_poles(i) - pole), 5e-3) << design.closed_loop_poles(i);
  }
  EXPECT_LT(design.spectral_radius, 1.0);
  EXPECT_GT(design.controller_eigenvector_condition, 1e3);  // honest: a defective pole is ill-conditioned
  // The 12 observer poles sit at pole^10 (from the requested, not the perturbed achieved poles).
  for (const auto& o : design.requested_observer_poles) EXPECT_NEAR(o.real(), std::pow(pole, 10), 1e-12);
  EXPECT_LT(design.observer_spectral_radius, 0.95);
}

TEST(RadialDesign, ExplicitDistinctPolesAreReachedTightly) {
  const MachineParameters p;
  auto request = rt::design::default_request(p, DesignMethod::pole_placement);
  const auto ref = test_support::reference_case("place_distinct_real");
  for (const auto& z : ref["inputs"]["poles"]) request.requested_poles.emplace_back(z.get<double>(), 0.0);
  const auto design = rt::design::design_radial(p, request);
  EXPECT_EQ(design.placement_method_used, rt::design::PlacementMethod::robust);
  EXPECT_LT(design.controller_max_pole_error, 1e-8);
  for (Eigen::Index i = 0; i < 16; ++i) {
    double best = 1.0;
    for (const auto& z : request.requested_poles) best = std::min(best, std::abs(design.closed_loop_poles(i) - z));
    EXPECT_LT(best, 1e-7);
  }
  EXPECT_TRUE(std::isfinite(design.controller_eigenvector_condition));
}

TEST(RadialDesign, IntegratorConventionsGiveTheSameController) {
  // x_I with g = T_s is T_s times x_I with g = 1; weighting it by w/T_s² is the same cost, so K
  // is unchanged and K_I scales by 1/T_s (the documented meaning of the integral weight).
  const MachineParameters p;
  auto paper = rt::design::default_request(p, DesignMethod::lqr);
  paper.integrator_gain_s = 1.0;
  paper.integral_weight = 1e6;
  auto physical = paper;
  physical.integrator_gain_s = p.sample_time_s;
  physical.integral_weight = 1e6 / (p.sample_time_s * p.sample_time_s);
  const auto a = rt::design::design_radial(p, paper);
  const auto b = rt::design::design_radial(p, physical);
  EXPECT_LT((a.k - b.k).norm() / a.k.norm(), 1e-7);
  EXPECT_LT((a.k_i - b.k_i * p.sample_time_s).norm() / a.k_i.norm(), 1e-7);
}

TEST(RadialDesign, GainSetCarriesTheDesign) {
  const MachineParameters p;
  const auto design = rt::design::design_radial(p, rt::design::default_request(p, DesignMethod::lqr));
  const auto set = rt::design::to_radial_gain_set(design);
  EXPECT_EQ(set.n_states, 12);
  EXPECT_EQ(set.phi.rows(), 12);
  EXPECT_DOUBLE_EQ(set.sample_time_s, 50e-6);
  EXPECT_DOUBLE_EQ(set.integrator_gain_s, 1.0);
  EXPECT_EQ((set.k - design.k).norm(), 0.0);
  EXPECT_EQ((set.l - design.l).norm(), 0.0);
  EXPECT_EQ((Eigen::MatrixXd(set.k_i) - design.k_i).norm(), 0.0);
}

TEST(RadialDesign, BadRequestsNameTheField) {
  const MachineParameters p;
  auto expect_field = [&](rt::design::RadialDesignRequest request, const std::string& field, DesignErrorCode code) {
    try {
      (void)rt::design::design_radial(p, request);
      ADD_FAILURE() << "expected an error for " << field;
    } catch (const rt::design::DesignError& error) {
      EXPECT_EQ(error.field(), field) << error.what();
      EXPECT_EQ(error.code(), code) << error.what();
    }
  };
  auto base = rt::design::default_request(p, DesignMethod::lqr);
  auto r = base;
  r.max_output_deviation_m = 0.0;
  expect_field(r, "max_output_deviation_m", DesignErrorCode::invalid_input);
  r = base;
  r.max_input_a = std::nan("");
  expect_field(r, "max_input_a", DesignErrorCode::invalid_input);
  r = base;
  r.integral_weight = -1.0;
  expect_field(r, "integral_weight", DesignErrorCode::invalid_input);
  r = base;
  r.observer_factor = 0.5;
  expect_field(r, "observer_factor", DesignErrorCode::invalid_input);
  r = rt::design::default_request(p, DesignMethod::pole_placement);
  r.requested_poles = std::vector<std::complex<double>>(16, {1.2, 0.0});
  expect_field(r, "requested_poles[0]", DesignErrorCode::invalid_input);
  r.requested_poles = std::vector<std::complex<double>>(3, {0.9, 0.0});
  expect_field(r, "requested_poles", DesignErrorCode::invalid_input);
  r.requested_poles = std::vector<std::complex<double>>(16, {0.9, 0.0});
  r.requested_poles[0] = {0.9, 0.1};
  expect_field(r, "requested_poles", DesignErrorCode::invalid_input);
  r = base;
  r.requested_observer_poles = std::vector<std::complex<double>>(12, {0.5, 0.0});
  expect_field(r, "observer_poles", DesignErrorCode::invalid_input);  // Kalman has no poles to request
  r.observer_method = rt::design::ObserverMethod::pole_placement;
  r.requested_observer_poles = std::vector<std::complex<double>>(12, {-1.5, 0.0});
  expect_field(r, "observer_poles[0]", DesignErrorCode::invalid_input);
  r = base;
  r.observer_process_noise_a = 0.0;
  expect_field(r, "observer_process_noise_a", DesignErrorCode::invalid_input);
  r = base;
  r.observer_sensor_noise_m = std::nan("");
  expect_field(r, "observer_sensor_noise_m", DesignErrorCode::invalid_input);
  MachineParameters broken;
  broken.current_stiffness_n_per_a = 0.0;
  EXPECT_THROW((void)rt::design::design_radial(broken, base), std::invalid_argument);
}

}  // namespace
