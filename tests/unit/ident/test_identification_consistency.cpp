// Consistency of the estimation chain with itself: the plant and the reference both come from
// rt/ident/flexible_model.cpp, so this shows only that FRF estimate, mode estimate and fit
// reproduce the model they were given — not that the model is right. Harness: the flexible model's
// ZOH form with one cycle of latency, the real runtime RadialController with an LQR gain set, sensor
// noise, a stepped sine from rt/excite; the indirect estimate must give the plant's exact FRF
// C(zI−Φ)⁻¹Γz⁻¹, which the direct Y/U estimate under feedback would not.
// The same code is checked against a truth it does not start from in tests/integration/ident
// (the digital twin's own linearisation and parameters, offset from every prior value), and the
// mode estimate and ISO limits below against closed forms.
#include <cmath>
#include <memory>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "rt/control/radial_controller.hpp"
#include "rt/ident/flexible_model.hpp"
#include "rt/ident/frf.hpp"
#include "rt/ident/iso_zones.hpp"
#include "rt/ident/mode_estimate.hpp"
#include "rt/ident/parameter_fit.hpp"
#include "rt/ident/retune.hpp"

using namespace rt;

namespace {

ident::FlexibleModelParameters plant_truth() {
  model::MachineParameters m;
  auto p = ident::flexible_parameters_from_machine(m, 1);
  p.position_stiffness_n_per_m = {672e3 * 1.05, 672e3 * 0.96};
  p.current_stiffness_n_per_a = {29.0 * 0.97, 29.0 * 1.04};
  p.bending_frequency_hz = 580.0;
  p.bending_damping_ratio = 0.01;
  p.shape_bearing = {-0.12, -0.10};
  p.shape_sensor = {0.40, 0.44};
  return p;
}

/// Runs the schedule on x⁺ = Φx + Γw, w⁺ = u (one cycle latency), y = Cx + noise.
std::vector<excite::PointRecord> run_closed_loop(const ident::FlexibleModelParameters& truth,
                                                 const control::RadialGainSet& gains, const excite::SteppedSinePlan& plan,
                                                 double noise_m) {
  ident::FlexibleModelParameters p0 = truth;
  p0.latency_cycles = 0;
  const model::DiscreteStateSpace plant = ident::build_flexible_discrete(p0);
  control::RadialController ctrl;
  EXPECT_TRUE(ctrl.load(gains).ok);
  auto gen = std::make_unique<excite::SteppedSine>();
  gen->load(excite::compile_plan(plan, plant.sample_time_s));
  gen->start();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(plant.phi.rows());
  Eigen::Vector4d w = Eigen::Vector4d::Zero();
  control::RadialVector sent = control::RadialVector::Zero();
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, noise_m);
  while (gen->status() != excite::RunStatus::completed && gen->status() != excite::RunStatus::aborted) {
    control::RadialVector y = plant.c * x;
    for (int i = 0; i < 4; ++i) y(i) += noise(rng);
    control::RadialVector u = ctrl.update(y, control::RadialVector::Zero(), sent);
    excite::CycleSignals s;
    for (int i = 0; i < 4; ++i) {
      s.position_m[i] = y(i);
      s.current_a[i] = u(i);
    }
    gen->step(s);
    for (int i = 0; i < 4; ++i) u(i) = s.current_a[i];
    x = plant.phi * x + plant.gamma * w;
    w = u;
    sent = u;
  }
  EXPECT_EQ(gen->status(), excite::RunStatus::completed);
  return ident::collect_records(*gen);
}

excite::SteppedSinePlan quick_plan() {
  excite::SteppedSinePlan plan;
  plan.f_min_hz = 20.0;
  plan.f_max_hz = 750.0;
  plan.points = 16;
  plan.extra_frequencies_hz = ident::refinement_frequencies(580.0, 0.06, 9);
  plan.settle_min_s = 0.02;
  plan.block_min_s = 0.01;
  plan.max_measure_s = 0.4;
  return plan;
}

}  // namespace

TEST(IdentificationConsistency, IndirectEstimateReproducesTheModelPlantAndTheFitItsParameters) {
  const ident::FlexibleModelParameters truth = plant_truth();
  // Controller designed on the nominal Table 1 model (what the operator knows).
  const ident::RetuneResult design = ident::retune_lqr(ident::flexible_parameters_from_machine(model::MachineParameters{}, 1));
  ASSERT_TRUE(design.stable);
  const auto records = run_closed_loop(truth, design.gains, quick_plan(), 0.2e-6);
  const ident::FrfEstimate est = ident::estimate_frf(records);
  ASSERT_GE(est.radial.size(), 22u);  // 16 + 9 requested, coinciding coherent bins merge
  std::vector<double> f;
  for (const auto& p : est.radial) f.push_back(p.frequency_hz);
  const auto exact = ident::flexible_frf(truth, f);
  for (std::size_t k = 0; k < f.size(); ++k) {
    for (int i = 0; i < 4; ++i) {
      const std::complex<double> ratio = est.radial[k].plant(i, i) / exact[k](i, i);
      EXPECT_LT(std::abs(20 * std::log10(std::abs(ratio))), 1.0) << f[k] << " Hz, " << i;  // noise-limited, short plan
      EXPECT_LT(std::abs(std::arg(ratio)) * 180 / std::numbers::pi, 5.0) << f[k] << " Hz, " << i;
    }
  }
  const ident::ModeEstimate mode = ident::estimate_first_mode(est.radial);
  ASSERT_TRUE(mode.found) << mode.note;
  EXPECT_NEAR(mode.frequency_hz, 580.0, 5.8);

  model::MachineParameters machine;
  auto start = ident::flexible_parameters_from_machine(machine, 1);
  start.bending_frequency_hz = mode.frequency_hz;
  start.bending_damping_ratio = std::clamp(mode.damping_ratio, 1e-3, 0.1);
  const ident::FitResult fit = ident::fit_model(est.radial, start);
  for (int e = 0; e < 2; ++e) {
    EXPECT_NEAR(fit.model.position_stiffness_n_per_m[e], truth.position_stiffness_n_per_m[e], 0.02 * truth.position_stiffness_n_per_m[e]);
    EXPECT_NEAR(fit.model.current_stiffness_n_per_a[e], truth.current_stiffness_n_per_a[e], 0.02 * truth.current_stiffness_n_per_a[e]);
  }
  EXPECT_NEAR(fit.model.bending_frequency_hz, 580.0, 0.005 * 580.0);
  EXPECT_NEAR(fit.model.bending_damping_ratio, 0.01, 0.002);
  EXPECT_LT(fit.final_rms, fit.initial_rms);
  // identifiable products φ_c,i·φ_a,j
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      EXPECT_NEAR(fit.model.shape_sensor[i] * fit.model.shape_bearing[j], truth.shape_sensor[i] * truth.shape_bearing[j],
                  0.05 * std::abs(truth.shape_sensor[i] * truth.shape_bearing[j]));
}

TEST(IsoZones, LimitsAndClassification) {
  const auto s = ident::iso14839_3_sensitivity_limits();
  EXPECT_EQ(ident::classify(2.9, s), ident::IsoZone::A);
  EXPECT_EQ(ident::classify(3.0, s), ident::IsoZone::A);
  EXPECT_EQ(ident::classify(3.5, s), ident::IsoZone::B);
  EXPECT_EQ(ident::classify(4.5, s), ident::IsoZone::C);
  EXPECT_EQ(ident::classify(5.5, s), ident::IsoZone::D);
  EXPECT_EQ(ident::classify(NAN, s), ident::IsoZone::D);
  EXPECT_NEAR(20 * std::log10(s.ab), 9.54, 0.01);
  const auto d = ident::iso14839_2_displacement_limits(0.3e-3);
  EXPECT_NEAR(d.ab, 90e-6, 1e-12);
  EXPECT_NEAR(d.bc, 120e-6, 1e-12);
  EXPECT_NEAR(d.cd, 150e-6, 1e-12);
  EXPECT_FALSE(d.source.empty());
  EXPECT_THROW(ident::iso14839_2_displacement_limits(0.0), std::invalid_argument);
}

// Levy's fit on an exact single-mode FRF plus a constant background gives ω_n and ζ exactly.
TEST(ModeEstimate, LevyFitOnAClosedFormResonance) {
  std::vector<ident::FrfPoint> frf;
  const double fn = 612.0, zeta = 0.008, wn = 2 * std::numbers::pi * fn;
  for (int k = 0; k < 60; ++k) {
    ident::FrfPoint p;
    p.frequency_hz = 200.0 + 10.0 * k;
    const std::complex<double> s(0.0, 2 * std::numbers::pi * p.frequency_hz);
    const std::complex<double> g = 1e-6 / (s * s) * 1e5 + 2e-7 * wn * wn / (s * s + 2 * zeta * wn * s + wn * wn);
    for (int i = 0; i < 4; ++i) p.plant(i, i) = g;
    frf.push_back(p);
  }
  const ident::ModeEstimate m = ident::estimate_first_mode(frf, 150.0, 0.03);
  ASSERT_TRUE(m.found) << m.note;
  EXPECT_NEAR(m.frequency_hz, fn, 0.003 * fn);
  EXPECT_NEAR(m.damping_ratio, zeta, 0.1 * zeta);
}
