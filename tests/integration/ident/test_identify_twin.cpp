// Step VI and the retune on the digital twin, in virtual time (fixed seed). The identification code
// sees only the loop; the twin's truth (its own linearisation and parameters) is read here to judge it.
#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>

#include "rt/ident/flexible_model.hpp"
#include "rt/ident/frf.hpp"
#include "rt/ident/identification_run.hpp"
#include "rt/ident/iso_zones.hpp"
#include "rt/ident/mode_estimate.hpp"
#include "rt/ident/parameter_fit.hpp"
#include "rt/ident/retune.hpp"
#include "tests/support/twin_rig.hpp"

using namespace rt;

namespace {
constexpr double kTs = 50e-6;
double db(std::complex<double> a, std::complex<double> b) { return 20.0 * std::log10(std::abs(a) / std::abs(b)); }
double deg(std::complex<double> a, std::complex<double> b) { return std::arg(a / b) * 180.0 / std::numbers::pi; }

ident::IdentificationOutcome identify(test_support::TwinRig& rig, const excite::SteppedSinePlan& plan) {
  ident::ExcitationSession session(excite::compile_plan(plan, kTs));
  return ident::run_identification_virtual(*rig.loop, rig.clock, session);
}
}  // namespace

TEST(IdentifyTwin, FullPlanFrfModeFitAndRetune) {
  const twin::RigSimParameters truth = test_support::rig_truth();
  test_support::TwinRig rig(truth);
  rig.levitate(0.5);

  // Pass 1: the full default plan, 1–750 Hz over the four radial inputs.
  excite::SteppedSinePlan plan;
  const ident::IdentificationOutcome pass1 = identify(rig, plan);
  std::printf("pass 1: %s, %zu points, rig %.1f s, wall %.2f s\n", excite::to_string(pass1.status), pass1.records.size(),
              pass1.rig_time_s, pass1.wall_time_s);
  ASSERT_EQ(pass1.status, excite::RunStatus::completed) << excite::to_string(pass1.abort_reason) << " " << pass1.stop_detail;
  ASSERT_EQ(rig.loop->state(), control::RigState::levitating);
  const ident::ModeEstimate coarse = ident::estimate_first_mode(ident::estimate_frf(pass1.records).radial);
  ASSERT_GT(coarse.coarse_frequency_hz, 0.0) << coarse.note;

  // Pass 2: a dense band around the peak found.
  excite::SteppedSinePlan dense = plan;
  dense.extra_frequencies_hz = ident::refinement_frequencies(coarse.coarse_frequency_hz, 0.08, 21);
  dense.points = 1;
  dense.f_min_hz = dense.f_max_hz = dense.extra_frequencies_hz.front();
  const ident::IdentificationOutcome pass2 = identify(rig, dense);
  ASSERT_EQ(pass2.status, excite::RunStatus::completed);
  std::vector<excite::PointRecord> all = pass1.records;
  all.insert(all.end(), pass2.records.begin(), pass2.records.end());
  const ident::FrfEstimate est = ident::estimate_frf(all);
  ASSERT_GE(est.radial.size(), 50u);

  // 1. FRF vs the twin's own linearisation (times the loop's one-cycle staging, SimBus latency 1).
  std::vector<double> f;
  for (const auto& p : est.radial) f.push_back(p.frequency_hz);
  const auto lin = rig.bus->twin().linearised_plant_frf(f);
  double worst_db = 0.0, worst_deg = 0.0;
  int checked = 0;
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (f[k] < 10.0 || f[k] > 750.0) continue;
    const ident::Matrix4cd t = lin[k] * std::polar(1.0, -2.0 * std::numbers::pi * f[k] * kTs);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        const bool significant = i == j || std::abs(t(i, j)) >= 0.1 * std::abs(t(i, i));
        if (!significant) continue;
        ++checked;
        const double e_db = db(est.radial[k].plant(i, j), t(i, j)), e_deg = deg(est.radial[k].plant(i, j), t(i, j));
        worst_db = std::max(worst_db, std::abs(e_db));
        worst_deg = std::max(worst_deg, std::abs(e_deg));
        EXPECT_LT(std::abs(e_db), 1.0) << f[k] << " Hz G(" << i << "," << j << ")";
        EXPECT_LT(std::abs(e_deg), 5.0) << f[k] << " Hz G(" << i << "," << j << ")";
      }
  }
  std::printf("FRF vs twin: %d element-points, worst %.3f dB, %.3f deg\n", checked, worst_db, worst_deg);

  // 2. Mode from the FRF (non-parametric) and the model fit.
  const ident::ModeEstimate mode = ident::estimate_first_mode(est.radial);
  ASSERT_TRUE(mode.found) << mode.note;
  const double f_true = truth.bending.frequency_hz;
  std::printf("mode (Levy): %.2f Hz, zeta %.4f (twin %.1f Hz, %.4f)\n", mode.frequency_hz, mode.damping_ratio, f_true,
              truth.bending.damping_ratio);
  EXPECT_NEAR(mode.frequency_hz, f_true, 0.01 * f_true);

  model::MachineParameters machine;
  ident::FlexibleModelParameters start = ident::flexible_parameters_from_machine(machine, 1);
  start.bending_frequency_hz = mode.frequency_hz;
  start.bending_damping_ratio = std::clamp(mode.damping_ratio, 1e-3, 0.1);
  const ident::FitResult fit = ident::fit_model(est.radial, start);
  const auto& m = fit.model;
  std::printf("fit: %d it, rms %.4f -> %.4f, max %.3f dB %.3f deg\n", fit.iterations, fit.initial_rms, fit.final_rms,
              fit.max_magnitude_error_db, fit.max_phase_error_deg);
  std::printf("  K_x D %.0f (twin %.0f)  ND %.0f (%.0f)  K_i D %.3f (%.3f)  ND %.3f (%.3f)\n", m.position_stiffness_n_per_m[0],
              truth.bearing_d.position_stiffness_n_per_m, m.position_stiffness_n_per_m[1], truth.bearing_nd.position_stiffness_n_per_m,
              m.current_stiffness_n_per_a[0], truth.bearing_d.current_stiffness_n_per_a, m.current_stiffness_n_per_a[1],
              truth.bearing_nd.current_stiffness_n_per_a);
  std::printf("  f_f %.2f Hz zeta %.5f  w_bw %.0f rad/s  phi_a %.4f %.4f phi_c %.4f %.4f\n", m.bending_frequency_hz,
              m.bending_damping_ratio, m.actuator_bandwidth_rad_s, m.shape_bearing[0], m.shape_bearing[1], m.shape_sensor[0],
              m.shape_sensor[1]);
  EXPECT_NEAR(m.position_stiffness_n_per_m[0], truth.bearing_d.position_stiffness_n_per_m, 0.03 * truth.bearing_d.position_stiffness_n_per_m);
  EXPECT_NEAR(m.position_stiffness_n_per_m[1], truth.bearing_nd.position_stiffness_n_per_m, 0.03 * truth.bearing_nd.position_stiffness_n_per_m);
  EXPECT_NEAR(m.current_stiffness_n_per_a[0], truth.bearing_d.current_stiffness_n_per_a, 0.03 * truth.bearing_d.current_stiffness_n_per_a);
  EXPECT_NEAR(m.current_stiffness_n_per_a[1], truth.bearing_nd.current_stiffness_n_per_a, 0.03 * truth.bearing_nd.current_stiffness_n_per_a);
  EXPECT_NEAR(m.bending_frequency_hz, f_true, 0.01 * f_true);
  // identifiable shape: φ_c,i·φ_a,j products vs the twin's
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const double t_prod = (i ? truth.bending.shape_sensor_nd : truth.bending.shape_sensor_d) *
                            (j ? truth.bending.shape_bearing_nd : truth.bending.shape_bearing_d);
      EXPECT_NEAR(m.shape_sensor[i] * m.shape_bearing[j], t_prod, 0.05 * std::abs(t_prod)) << i << j;
    }

  // 3. Retune on the updated model and activate it (bumpless load while levitating).
  const ident::RetuneResult rt_result = ident::retune_lqr(m);
  std::printf("retune: stable %d, rho %.5f / %.5f, predicted peak %.3f zone %c\n", rt_result.stable,
              rt_result.controller_spectral_radius, rt_result.observer_spectral_radius, rt_result.worst_peak,
              ident::to_char(rt_result.zone));
  ASSERT_TRUE(rt_result.stable);
  loop::Command load;
  load.type = loop::CommandType::load_gains;
  load.gain_set_id = 2;
  load.radial = rt_result.gains;
  rig.loop->commands().try_push(load);
  rig.run(0.5);
  ASSERT_EQ(rig.loop->state(), control::RigState::levitating);
  EXPECT_EQ(rig.loop->snapshot().gain_set_id, 2u);

  // 4. Measured sensitivity with the retuned controller: ISO 14839-3 zone A or B.
  excite::SteppedSinePlan check;
  check.f_min_hz = 5.0;
  check.points = 24;
  const ident::IdentificationOutcome pass3 = identify(rig, check);
  ASSERT_EQ(pass3.status, excite::RunStatus::completed);
  const ident::FrfEstimate after = ident::estimate_frf(pass3.records);
  // The loop's estimator is fed the applied current (excitation included), so U/D is not the
  // classical input sensitivity; ISO 14839-3 wants (I − H·G)⁻¹ with the injection unknown to the
  // controller: evaluate it with the measured plant and the controller's own transfer function.
  std::vector<double> f_after;
  std::vector<ident::Matrix4cd> g_after;
  for (const auto& p : after.radial) {
    f_after.push_back(p.frequency_hz);
    g_after.push_back(p.plant);
  }
  const auto from_measured = ident::predicted_input_sensitivity(rt_result.gains, g_after, f_after);
  const auto predicted = ident::predicted_input_sensitivity(rt_result.gains, ident::flexible_frf(m, f_after), f_after);
  double peak = 0.0, peak_f = 0.0, predicted_peak = 0.0;
  for (std::size_t k = 0; k < f_after.size(); ++k)
    for (int j = 0; j < 4; ++j) {
      predicted_peak = std::max(predicted_peak, std::abs(predicted[k](j, j)));
      if (std::abs(from_measured[k](j, j)) > peak) {
        peak = std::abs(from_measured[k](j, j));
        peak_f = f_after[k];
      }
    }
  const ident::ZoneLimits lim = ident::iso14839_3_sensitivity_limits();
  const ident::IsoZone zone = ident::classify(peak, lim);
  std::printf("sensitivity peak from the measured plant %.3f at %.1f Hz; predicted on the fitted model %.3f "
              "(whole band %.3f at %.0f Hz): ISO 14839-3 zone %c\n",
              peak, peak_f, predicted_peak, rt_result.worst_peak, rt_result.sensitivity_peak_hz.maxCoeff(), ident::to_char(zone));
  EXPECT_TRUE(zone == ident::IsoZone::A || zone == ident::IsoZone::B);
  EXPECT_NEAR(peak, predicted_peak, 0.1 * predicted_peak);

  // 5. ISO 14839-2 orbit zone in levitation with the retuned controller.
  double orbit = 0.0;
  for (int k = 0; k < 2000; ++k) {
    rig.run(50e-6);
    const auto& s = rig.loop->last_sample();
    orbit = std::max({orbit, std::hypot(s.position_m[0], s.position_m[1]), std::hypot(s.position_m[2], s.position_m[3])});
  }
  const ident::IsoZone orbit_zone = ident::classify(orbit, ident::iso14839_2_displacement_limits(machine.backup_clearance_m));
  std::printf("orbit 0-peak %.2f um: ISO 14839-2 zone %c\n", orbit * 1e6, ident::to_char(orbit_zone));
  EXPECT_EQ(orbit_zone, ident::IsoZone::A);
}

// The axial input: G_z = Z/I_z from the same indirect closed-loop estimate, judged against the
// twin's own linearised axial channel (mass, negative stiffness, axial drive), to the same 1 dB / 5°.
TEST(IdentifyTwin, AxialFrfMatchesTheTwinsLinearisedAxialChannel) {
  const twin::RigSimParameters truth = test_support::rig_truth();
  test_support::TwinRig rig(truth);
  rig.levitate(0.3);

  excite::SteppedSinePlan plan;
  plan.inputs = {excite::ExcitationInput::axial};
  plan.f_min_hz = 10.0;
  plan.points = 16;
  const ident::IdentificationOutcome run = identify(rig, plan);
  std::printf("axial: %s, %zu points, rig %.1f s, wall %.2f s\n", excite::to_string(run.status), run.records.size(),
              run.rig_time_s, run.wall_time_s);
  ASSERT_EQ(run.status, excite::RunStatus::completed) << excite::to_string(run.abort_reason) << " " << run.stop_detail;
  ASSERT_EQ(rig.loop->state(), control::RigState::levitating);
  const ident::FrfEstimate est = ident::estimate_frf(run.records);
  ASSERT_EQ(est.axial.size(), 16u);
  EXPECT_TRUE(est.radial.empty());  // no radial experiment ran

  std::vector<double> f;
  for (const auto& p : est.axial) f.push_back(p.frequency_hz);
  const auto lin = rig.bus->twin().linearised_axial_frf(f);
  double worst_db = 0.0, worst_deg = 0.0;
  for (std::size_t k = 0; k < f.size(); ++k) {
    // The loop stages its outputs by one cycle (SimBus latency 1), as for the radial channels.
    const std::complex<double> t = lin[k] * std::polar(1.0, -2.0 * std::numbers::pi * f[k] * kTs);
    const double e_db = db(est.axial[k].plant, t), e_deg = deg(est.axial[k].plant, t);
    worst_db = std::max(worst_db, std::abs(e_db));
    worst_deg = std::max(worst_deg, std::abs(e_deg));
    EXPECT_LT(std::abs(e_db), 1.0) << f[k] << " Hz G_z";
    EXPECT_LT(std::abs(e_deg), 5.0) << f[k] << " Hz G_z";
    EXPECT_GT(est.axial[k].coherence, 0.9) << f[k] << " Hz";
  }
  std::printf("axial FRF vs twin: %zu points, worst %.3f dB, %.3f deg\n", f.size(), worst_db, worst_deg);
  // Independent sanity check of the twin's linearisation itself: far below the current loop's
  // bandwidth and above the negative-stiffness corner, |G_z| → K_i,ax / (m·ω²) (a free mass).
  const double m = truth.rotor.mass_kg, ki = truth.axial.current_stiffness_n_per_a, kx = truth.axial.position_stiffness_n_per_m;
  const double f_check = 60.0, w = 2.0 * std::numbers::pi * f_check;
  const auto g60 = rig.bus->twin().linearised_axial_frf({f_check});
  EXPECT_NEAR(std::abs(g60[0]), ki / (m * w * w + kx), 0.05 * ki / (m * w * w + kx));
}
