// Step VI and the retune on the digital twin, in virtual time (fixed seed), lifted with the default
// rigid design. The twin's truth is offset from every value the identification starts from
// (tests/support/twin_rig.hpp: offset_truth), and the results are judged against the
// twin's own linearisation and parameters.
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
#include "tests/integration/ident/ident_flow.hpp"
#include "tests/support/twin_rig.hpp"

using namespace rt;

namespace {
constexpr double kTs = 50e-6;
double db(std::complex<double> a, std::complex<double> b) { return 20.0 * std::log10(std::abs(a) / std::abs(b)); }
double deg(std::complex<double> a, std::complex<double> b) { return std::arg(a / b) * 180.0 / std::numbers::pi; }

ident::IdentificationOutcome identify(test_support::TwinRig& rig, const excite::SteppedSinePlan& plan) {
  return test_support::run_stepped_sine(rig, plan);
}
}  // namespace

TEST(IdentifyTwin, OffsetTruthFrfModeFitAndRetune) {
  const model::MachineParameters machine = test_support::model_machine();
  const twin::RigSimParameters truth = test_support::offset_truth(machine);
  test_support::TwinRig rig(truth, machine);
  rig.levitate(0.5);

  // The default plan (1–750 Hz, 36 points, four radial inputs), then 21 points around the mode it found.
  const test_support::FlowResult run = test_support::identify_with_refinement(rig, excite::SteppedSinePlan{});
  std::printf("stepped sine: %zu points, rig %.1f s, wall %.2f s, coarse mode %.1f Hz, peak current %.2f A, peak |y| %.1f um\n",
              run.records.size(), run.rig_time_s, run.wall_time_s, run.coarse_mode_hz, run.peak_current_a,
              run.peak_displacement_m * 1e6);
  ASSERT_TRUE(run.finished) << run.detail;
  ASSERT_EQ(rig.loop->state(), control::RigState::levitating);
  const ident::FrfEstimate& est = run.frf;
  ASSERT_GE(est.radial.size(), 50u);
  EXPECT_LE(run.peak_current_a, excite::SteppedSinePlan{}.current_limit_a);

  // 1. FRF vs the twin's own linearisation (times the loop's one-cycle staging, SimBus latency 1).
  const test_support::FrfError frf = test_support::frf_error(est, rig.bus->twin());
  std::printf("FRF vs twin: %d element-points, worst %.3f dB (%.1f Hz), %.3f deg (%.1f Hz, G%d%d, coherence %.4f, %.2f of the "
              "row's largest)\n",
              frf.element_points, frf.worst_db, frf.worst_db_hz, frf.worst_deg, frf.worst_deg_hz, frf.worst_deg_element[0],
              frf.worst_deg_element[1], frf.worst_deg_coherence, frf.worst_deg_relative_size);
  std::printf("  confident (sigma <= 2.5 %%) element-points: worst %.3f dB, %.3f deg; %d with a larger sigma; %d outside "
              "1 dB / 5 deg and 3 sigma\n",
              frf.worst_db_confident, frf.worst_deg_confident, frf.unconfident_points, frf.unflagged_outliers);
  EXPECT_GT(frf.element_points, 300);
  // docs/ident.md: the stepped sine measures the excited axis to 1 % (its extension criterion); a cross
  // term it only sees in passing can stay noisy (on this truth G(x_D, x_ND) at 571 Hz, γ² 0.78, 12°).
  // Where its own σ is 2.5 % or less it is within 1 dB / 5°, and nowhere is it off by more than that
  // without its σ saying so.
  EXPECT_LT(frf.worst_db_confident, 1.0);
  EXPECT_LT(frf.worst_deg_confident, 5.0);
  EXPECT_EQ(frf.unflagged_outliers, 0);

  // 2. Mode from the FRF (non-parametric) and the model fit (mass, inertia, geometry held at the model's).
  const test_support::FitErrors e = test_support::fit_errors(est, machine, truth);
  ASSERT_TRUE(e.mode.found) << e.mode.note;
  const double f_true = truth.bending.frequency_hz;
  std::printf("mode (Levy): %.2f Hz, zeta %.5f (twin %.1f Hz, %.4f)\n", e.mode.frequency_hz, e.mode.damping_ratio, f_true,
              truth.bending.damping_ratio);
  EXPECT_NEAR(e.mode.frequency_hz, f_true, 0.01 * f_true);
  const auto& m = e.fit.model;
  std::printf("fit: %d it, rms %.4f -> %.4f, max %.3f dB %.3f deg\n", e.fit.iterations, e.fit.initial_rms, e.fit.final_rms,
              e.fit.max_magnitude_error_db, e.fit.max_phase_error_deg);
  std::printf("  K_x D %+.3f %%  ND %+.3f %%  K_i D %+.3f %%  ND %+.3f %%  f_f %.2f Hz (%+.3f %%)  zeta %.5f (%+.1f %%)\n",
              100 * e.kx[0], 100 * e.kx[1], 100 * e.ki[0], 100 * e.ki[1], m.bending_frequency_hz, 100 * e.frequency,
              m.bending_damping_ratio, 100 * e.damping);
  std::printf("  w_bw %.0f rad/s  drive delay %.1f us  phi_a %.4f %.4f phi_c %.4f %.4f\n", m.actuator_bandwidth_rad_s, m.actuator_delay_s * 1e6, m.shape_bearing[0],
              m.shape_bearing[1], m.shape_sensor[0], m.shape_sensor[1]);
  // docs/ident.md: K_x, K_i per bearing and the mode within 0.5 %
  for (int end = 0; end < 2; ++end) {
    EXPECT_LT(std::abs(e.kx[end]), 0.005) << "K_x end " << end;
    EXPECT_LT(std::abs(e.ki[end]), 0.005) << "K_i end " << end;
  }
  EXPECT_LT(std::abs(e.frequency), 0.005);
  EXPECT_LT(std::abs(e.damping), 0.05);   // docs/ident.md: ζ within 5 % (measured +0.2 %)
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
  // From the default rigid design the rotor was lifted with: the gain set's leading states are the
  // rigid model's, so the switch carries them (with the flexible model's states first it trips).
  rig.loop->commands().try_push(load);
  double excursion = 0.0;
  for (int k = 0; k < 10000; ++k) {
    rig.run(50e-6);
    for (int c = 0; c < 4; ++c) excursion = std::max(excursion, std::abs(rig.loop->last_sample().position_m[c]));
  }
  std::printf("switch from the rigid design: largest |y| in 0.5 s %.1f um\n", excursion * 1e6);
  ASSERT_EQ(rig.loop->state(), control::RigState::levitating)
      << control::to_string(rig.loop->state()) << ": " << control::to_string(rig.loop->snapshot().last_trip_cause);
  EXPECT_LT(excursion, 0.1 * machine.backup_clearance_m);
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
  const model::MachineParameters machine = test_support::model_machine();
  const twin::RigSimParameters truth = test_support::offset_truth(machine);
  test_support::TwinRig rig(truth, machine);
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
