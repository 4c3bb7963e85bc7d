// Closed-loop runs of the realtime loop on the digital twin (SimBus, virtual time, fixed seed) and on
// the design model (step IV). Gain sets come from the project's own LQR / pole-placement designs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <chrono>
#include <cstdio>
#include <thread>

#include <Eigen/Dense>

#include "rt/loop/liftup.hpp"
#include "rt/loop/rig_runtime.hpp"
#include "tests/support/rig_fixture.hpp"

using namespace rt;
using control::RigState;
using control::TripCause;
using design::DesignMethod;

namespace {
const model::MachineParameters kMachine{};

twin::RigSimParameters twin_params() {
  twin::RigSimParameters p;  // Table 1 truth unless a test changes it
  p.simulation.seed = 7;
  return p;
}

// The twin has a 600 Hz first bending mode, non-collocated (sensor and bearing mode shapes of opposite
// sign). The design default observer is the steady-state Kalman predictor (rt/design/observer.hpp),
// which lifts and holds the twin. The paper's factor-faster pole-placement observer stays selectable:
// 4x lifts the twin, 10x destabilises the bending mode (the GainSwitch test switches 4x -> 3x).
control::RadialGainSet twin_lqr() { return rt_test::radial_gains(kMachine, DesignMethod::lqr); }

double gravity_current_a() { return kMachine.mass_kg * kMachine.gravity_m_per_s2 / (2.0 * kMachine.current_stiffness_n_per_a); }

loop::LiftupResult liftup_on_twin(const control::RadialGainSet& gains, loop::LiftupOptions options = {}) {
  bus::sim::SimBus bus(twin_params());
  return loop::run_liftup(bus, rt_test::loop_config(kMachine), gains, rt_test::axial_gains(kMachine), options);
}

loop::LiftupResult liftup_on_twin(DesignMethod method, loop::LiftupOptions options = {}) {
  return liftup_on_twin(rt_test::radial_gains(kMachine, method), options);
}

control::RadialGainSet gains_for(const design::RadialDesignRequest& request) {
  return design::to_radial_gain_set(design::design_radial(kMachine, request));
}

/// Lifted from the backup bearing, held within a few µm of the centre with the gravity current.
void expect_lifts_and_holds(const loop::LiftupResult& r, const char* what) {
  EXPECT_TRUE(r.reached_levitation) << what;
  EXPECT_EQ(r.trip_cause, TripCause::none) << what;
  for (int e = 0; e < 2; ++e) {
    EXPECT_LT(r.ends[e].final_error_m, 3e-6) << what << ": within a few µm of the centre";
    EXPECT_NEAR(r.ends[e].steady_rms_current_a, gravity_current_a(), 0.06) << what;
  }
}

void print(const char* name, const loop::LiftupResult& r) {
  for (int e = 0; e < 2; ++e)
    std::printf("%s %s: overshoot %.2f um, settling %.1f ms, peak %.2f A, steady rms %.3f A, final error %.2f um\n",
                name, e == 0 ? "D " : "ND", r.ends[e].overshoot_m * 1e6, r.ends[e].settling_time_s * 1e3,
                r.ends[e].peak_current_a, r.ends[e].steady_rms_current_a, r.ends[e].final_error_m * 1e6);
  for (const auto& f : r.failures) std::printf("  failure: %s\n", f.c_str());
  std::printf("  simulated %.2f s in %.2f s wall (%.0fx real time)\n", r.simulated_time_s, r.wall_time_s,
              r.simulated_time_s / std::max(r.wall_time_s, 1e-9));
}
}  // namespace

TEST(StepIV, LqrLiftUpOnTheDesignModelMeetsTheRequirements) {
  bus::DesignModelBus bus(bus::DesignModelBusConfig{});
  const loop::LiftupResult r = loop::run_liftup(bus, rt_test::loop_config(kMachine),
                                                rt_test::radial_gains(kMachine, DesignMethod::lqr),
                                                rt_test::axial_gains(kMachine));
  print("step IV LQR", r);
  EXPECT_TRUE(r.pass);
  EXPECT_TRUE(r.reached_levitation);
  for (int e = 0; e < 2; ++e) {
    // the design model has no noise: gravity current exactly m·g/(2K_i) per end
    EXPECT_NEAR(r.ends[e].steady_rms_current_a, gravity_current_a(), 0.02);
    EXPECT_LT(r.ends[e].final_error_m, 1e-6);
  }
  ASSERT_FALSE(r.traces.time_s.empty());
  EXPECT_NEAR(r.traces.position_m[1].front(), -kMachine.backup_clearance_m, 2e-6);  // starts on the backup bearing
}

TEST(StepV, LqrLiftsTheTwinToTheCentreWithGravityCurrent) {
  const loop::LiftupResult lqr = liftup_on_twin(DesignMethod::lqr);
  print("twin LQR", lqr);
  EXPECT_TRUE(lqr.pass);
  // m·g/(2K_i) = 1.97 A (the twin's default truth is Table 1); current noise 5 mA per axis
  expect_lifts_and_holds(lqr, "LQR, Kalman observer");
}

// The observer must not hang on an ulp. With the KNV-placed observer, m_n = 25 µm as
// 2.4999999999999998e-05 instead of 2.5e-05 once gave an L that could not lift the twin. The Kalman
// predictor's L does not depend on m_n at all (only K does), so every one of these designs lifts.
TEST(StepV, LqrDesignsWithMnPerturbedByUlpsAndOnePercentAllLiftAndHoldTheTwin) {
  const double m_n = 2.5e-05;
  std::vector<double> values = {m_n, m_n * 0.99, m_n * 1.01};
  double below = m_n, above = m_n;
  for (int ulps = 1; ulps <= 3; ++ulps) {
    below = std::nextafter(below, 0.0);
    above = std::nextafter(above, 1.0);
    values.push_back(below);
    values.push_back(above);
  }
  for (const double value : values) {
    auto request = design::default_request(kMachine, DesignMethod::lqr);
    request.max_output_deviation_m = value;
    const loop::LiftupResult r = liftup_on_twin(gains_for(request));
    char label[64];
    std::snprintf(label, sizeof label, "m_n = %.17g", value);
    print(label, r);
    expect_lifts_and_holds(r, label);
    EXPECT_TRUE(r.pass) << label;
  }
}

// The same default design against twins that differ from the design model the way a real rig
// would: K_x and K_i ±5 % at both bearings, the unmodelled bending mode at 540 / 660 Hz and with
// less damping (ζ 0.4 %). Every one must lift and hold.
TEST(StepV, DefaultLqrLiftsTwinsWithStiffnessAndBendingModeOffNominal) {
  struct Variant {
    const char* name;
    double kx_factor, ki_factor, bending_hz, bending_zeta;
  };
  const Variant variants[] = {{"K_x +5 %", 1.05, 1.0, 600.0, 0.007},  {"K_x -5 %", 0.95, 1.0, 600.0, 0.007},
                              {"K_i +5 %", 1.0, 1.05, 600.0, 0.007},  {"K_i -5 %", 1.0, 0.95, 600.0, 0.007},
                              {"mode 540 Hz", 1.0, 1.0, 540.0, 0.007}, {"mode 660 Hz", 1.0, 1.0, 660.0, 0.007},
                              {"K_x +5 %, K_i -5 %, 540 Hz, zeta 0.4 %", 1.05, 0.95, 540.0, 0.004}};
  const control::RadialGainSet gains = twin_lqr();
  for (const Variant& v : variants) {
    twin::RigSimParameters p = twin_params();
    for (twin::BearingParameters* b : {&p.bearing_d, &p.bearing_nd}) {
      b->position_stiffness_n_per_m *= v.kx_factor;
      b->current_stiffness_n_per_a *= v.ki_factor;
    }
    p.bending.frequency_hz = v.bending_hz;
    p.bending.damping_ratio = v.bending_zeta;
    bus::sim::SimBus bus(p);
    const loop::LiftupResult r =
        loop::run_liftup(bus, rt_test::loop_config(kMachine), gains, rt_test::axial_gains(kMachine));
    print(v.name, r);
    EXPECT_TRUE(r.pass) << v.name;
    EXPECT_TRUE(r.reached_levitation) << v.name;
    EXPECT_EQ(r.trip_cause, TripCause::none) << v.name;
    const double twin_ki = kMachine.current_stiffness_n_per_a * v.ki_factor;
    const double gravity_a = kMachine.mass_kg * kMachine.gravity_m_per_s2 / (2.0 * twin_ki);
    for (int e = 0; e < 2; ++e) {
      EXPECT_LT(r.ends[e].final_error_m, 3e-6) << v.name;
      EXPECT_NEAR(r.ends[e].steady_rms_current_a, gravity_a, 0.06) << v.name;  // the twin's own K_i
    }
  }
}

// Pole placement. The paper's initial choice, all 16 poles at z = exp(−√(K_x/m)·T_s) = 0.98806, did
// not lift while the observer was the factor-faster placement: its 12-fold observer pole z^4 (SB01BD,
// a defective eigenvalue) left the output saturated downward on the design model and on the twin.
// With the default Kalman observer the same controller K lifts and holds both. Its 16 coincident real
// poles give an aperiodic lift (overshoot ≈ 1 µm, LQR ≈ 20 µm), so Fig. 9's "pole placement
// overshoots more" needs a damped set: 8 pairs at the paper's natural frequency √(K_x/m) with
// ζ = 0.5…0.6 (ω_n 1…1.35·√(K_x/m)), which overshoots more than LQR and still meets the step IV
// requirements.
std::vector<std::complex<double>> damped_paper_frequency_poles() {
  const double omega0 = std::sqrt(kMachine.position_stiffness_n_per_m / kMachine.mass_kg);
  std::vector<std::complex<double>> poles;
  for (int i = 0; i < 8; ++i) {
    const double zeta = 0.5 * (1.0 + 0.03 * i), omega_n = omega0 * (1.0 + 0.05 * i);
    const std::complex<double> s(-zeta * omega_n, omega_n * std::sqrt(1.0 - zeta * zeta));
    const std::complex<double> z = std::exp(s * kMachine.sample_time_s);
    poles.push_back(z);
    poles.push_back(std::conj(z));
  }
  return poles;
}

TEST(StepV, PolePlacementLiftsTheTwinAndOvershootsMoreThanLqr) {
  const loop::LiftupResult lqr = liftup_on_twin(DesignMethod::lqr);
  const loop::LiftupResult paper = liftup_on_twin(DesignMethod::pole_placement);
  print("twin PP 16-fold", paper);
  expect_lifts_and_holds(paper, "paper's 16-fold pole, Kalman observer");
  EXPECT_TRUE(paper.pass);

  auto request = design::default_request(kMachine, DesignMethod::pole_placement);
  request.requested_poles = damped_paper_frequency_poles();
  const loop::LiftupResult damped = liftup_on_twin(gains_for(request));
  print("twin PP damped", damped);
  expect_lifts_and_holds(damped, "damped poles at the paper's frequency");
  EXPECT_TRUE(damped.pass);
  for (int e = 0; e < 2; ++e) {
    // the paper's Fig. 9: pole placement overshoots more than LQR
    EXPECT_GT(damped.ends[e].overshoot_m, 1.5 * lqr.ends[e].overshoot_m);
  }
}

// The cause of the old failure, kept as a regression fact: the same 16-fold K with the paper's
// factor-faster observer (4x, a 12-fold observer pole) does not lift, even on the noise-free design
// model; with the Kalman observer it does.
TEST(StepIV, PaperPolePlacementLiftsWithTheKalmanObserverButNotWithTheTwelveFoldObserver) {
  auto request = design::default_request(kMachine, DesignMethod::pole_placement);
  bus::DesignModelBus kalman_bus(bus::DesignModelBusConfig{});
  const loop::LiftupResult kalman = loop::run_liftup(kalman_bus, rt_test::loop_config(kMachine), gains_for(request),
                                                     rt_test::axial_gains(kMachine));
  print("step IV PP 16-fold, Kalman", kalman);
  EXPECT_TRUE(kalman.pass);
  request.observer_method = design::ObserverMethod::pole_placement;
  request.observer_factor = 4.0;
  const design::RadialDesign placed = design::design_radial(kMachine, request);
  std::printf("12-fold observer: eigenvector condition %.3g, max |L| %.3g\n", placed.observer_eigenvector_condition,
              placed.l.cwiseAbs().maxCoeff());
  bus::DesignModelBus placed_bus(bus::DesignModelBusConfig{});
  const loop::LiftupResult stuck = loop::run_liftup(placed_bus, rt_test::loop_config(kMachine),
                                                    design::to_radial_gain_set(placed), rt_test::axial_gains(kMachine));
  print("step IV PP 16-fold, 12-fold observer", stuck);
  EXPECT_FALSE(stuck.reached_levitation);
}

TEST(Supervisor, UnstableGainSetWhileLevitatedTripsWithCauseAndFreezesTheTouchdown) {
  bus::sim::SimBus bus(twin_params());
  loop::RigLoop loop(rt_test::loop_config(kMachine), bus);
  rt_test::LoopRunner run(loop);
  const auto good = twin_lqr();
  ASSERT_TRUE(loop.load_initial_gains(good, rt_test::axial_gains(kMachine), 1).ok);
  run.keep = false;
  ASSERT_TRUE(run.send(rt_test::command(loop::CommandType::lift)));
  ASSERT_TRUE(run.run_until(RigState::levitating, 1.0));
  run.run_s(0.1);
  // A deliberately unstable set: a tenth of the state feedback cannot hold the negative stiffness.
  loop::Command swap = rt_test::command(loop::CommandType::load_gains);
  swap.radial = good;
  swap.radial.k *= 0.1;
  swap.gain_set_id = 99;
  const std::uint64_t touchdowns_before = loop.snapshot().touchdowns;
  std::vector<telemetry::Sample> capture;
  telemetry::CaptureInfo info;
  while (loop.recorder().collect(capture, info)) {
  }  // the server collects continuously; start with free slots
  ASSERT_TRUE(run.send(swap));
  run.run_s(0.3);
  const loop::RuntimeSnapshot s = loop.snapshot();
  EXPECT_EQ(s.state, RigState::tripped);
  EXPECT_EQ(s.last_trip_cause, TripCause::position_limit);
  EXPECT_GT(s.last_trip_cycle, 0u);
  EXPECT_EQ(s.trips, 1u);
  EXPECT_GT(s.touchdowns, touchdowns_before) << "the rotor fell onto the backup bearing";
  bool found_trip = false;
  std::printf("trip at cycle %llu, captures %llu\n", static_cast<unsigned long long>(s.last_trip_cycle),
              static_cast<unsigned long long>(loop.recorder().captures()));
  while (loop.recorder().collect(capture, info)) {
    if (info.cause == telemetry::TriggerCause::trip) {
      found_trip = true;
      EXPECT_EQ(info.trigger_cycle, s.last_trip_cycle);
      EXPECT_EQ(capture.size(), info.pre_samples + info.post_samples);
      EXPECT_EQ(capture[info.pre_samples].cycle, s.last_trip_cycle);
    }
  }
  EXPECT_TRUE(found_trip);
  // every command but reset and trip is refused while tripped
  const char* why = nullptr;
  EXPECT_FALSE(run.send(rt_test::command(loop::CommandType::lift), &why));
  EXPECT_STREQ(why, "tripped: reset first");
  EXPECT_TRUE(run.send(rt_test::command(loop::CommandType::reset)));
  EXPECT_EQ(loop.state(), RigState::landed);
}

// Switches between two LQR designs (observer 4x → 3x faster than the loop) while levitated. The
// transfer is bumpless at the switch (output continuous; the largest current step stays at the noise
// level) and the transient while the new estimator settles keeps the rotor within the stated bound
// of 10 µm (0.033·C_min; measured ≈ 7 µm), far inside ISO 14839-2 zone A (0.3·C_min = 90 µm).
TEST(GainSwitch, BetweenTwoLqrDesignsWhileLevitatedStaysWithinTenMicrometres) {
  bus::sim::SimBus bus(twin_params());
  loop::RigLoop loop(rt_test::loop_config(kMachine), bus);
  rt_test::LoopRunner run(loop);
  ASSERT_TRUE(loop.load_initial_gains(twin_lqr(), rt_test::axial_gains(kMachine), 1).ok);
  run.keep = false;
  ASSERT_TRUE(run.send(rt_test::command(loop::CommandType::lift)));
  ASSERT_TRUE(run.run_until(RigState::levitating, 1.0));
  run.run_s(0.2);
  loop::Command swap = rt_test::command(loop::CommandType::load_gains);
  swap.radial = rt_test::radial_gains(kMachine, DesignMethod::lqr, 3.0);  // Kalman -> factor-3 observer
  swap.gain_set_id = 2;
  run.keep = true;
  ASSERT_TRUE(run.send(swap));
  run.run_s(0.2);
  double max_dev = 0.0, max_di = 0.0;
  for (std::size_t k = 1; k < run.samples.size(); ++k) {
    for (double p : run.samples[k].position_m) max_dev = std::max(max_dev, std::abs(p));
    for (int e = 0; e < 2; ++e)
      for (int a = 0; a < 2; ++a)
        max_di = std::max(max_di, std::abs(run.samples[k].current_ref_dq_a[e][a] - run.samples[k - 1].current_ref_dq_a[e][a]));
  }
  std::printf("gain switch LQR Kalman observer -> 3x observer: max |position| %.2f um, max current step %.3f A\n", max_dev * 1e6, max_di);
  EXPECT_LT(max_dev, 10e-6);
  EXPECT_LT(max_di, 0.5) << "no current step at the switch beyond the noise-driven cycle-to-cycle change";
  EXPECT_EQ(loop.state(), RigState::levitating);
  EXPECT_EQ(loop.snapshot().gain_set_id, 2u);
}

namespace {
// Expected 1× sensor phasors from the twin's own linearisation (H(z) = C(zI − Φ)⁻¹Γ at standstill)
// closed with the gain set in the loop's predictor form, for the twin's runout (an output
// disturbance d) and unbalance (a bearing force, entered as the equivalent current F/K_i):
//   x(k+1) = Φx + Γ(u + w),  y = Cx + d,  u(k) = −K x̂(k) − K_I x_I(k)
//   x̂(k+1) = Φ_c x̂ + Γ_c u + L(y − C_c x̂),  x_I(k+1) = x_I + g·y
Eigen::Vector4cd expected_sync_phasors(const twin::DigitalTwin& tw, const control::RadialGainSet& g, double omega) {
  const twin::LinearisedPlant p = tw.linearised_plant();
  const twin::RigSimParameters& tp = tw.true_parameters();
  const int np = static_cast<int>(p.phi.rows()), nc = g.n_states, n = np + nc + 4;
  const Eigen::MatrixXd K = g.k, KI = g.k_i, Phc = g.phi, Gac = g.gamma, Cc = g.c, L = g.l;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  A.block(0, 0, np, np) = p.phi;
  A.block(0, np, np, nc) = -p.gamma * K;
  A.block(0, np + nc, np, 4) = -p.gamma * KI;
  A.block(np, 0, nc, np) = L * p.c;
  A.block(np, np, nc, nc) = Phc - Gac * K - L * Cc;
  A.block(np, np + nc, nc, 4) = -Gac * KI;
  A.block(np + nc, 0, 4, np) = g.integrator_gain_s * p.c;
  A.block(np + nc, np + nc, 4, 4) = Eigen::Matrix4d::Identity();
  Eigen::MatrixXd Bd = Eigen::MatrixXd::Zero(n, 4), Bw = Eigen::MatrixXd::Zero(n, 4);
  Bd.block(np, 0, nc, 4) = L;
  Bd.block(np + nc, 0, 4, 4) = g.integrator_gain_s * Eigen::Matrix4d::Identity();
  Bw.block(0, 0, np, 4) = p.gamma;
  Eigen::MatrixXd Cy = Eigen::MatrixXd::Zero(4, n);
  Cy.block(0, 0, 4, np) = p.c;
  const std::complex<double> z = std::polar(1.0, omega * p.sample_time_s);
  const Eigen::MatrixXcd R = (z * Eigen::MatrixXcd::Identity(n, n) - A.cast<std::complex<double>>()).inverse();
  const Eigen::MatrixXcd Hd = Cy.cast<std::complex<double>>() * R * Bd.cast<std::complex<double>>() + Eigen::MatrixXcd::Identity(4, 4);
  const Eigen::MatrixXcd Hw = Cy.cast<std::complex<double>>() * R * Bw.cast<std::complex<double>>();
  const std::complex<double> j(0.0, 1.0);
  // x = r cos(θ+φ) → phasor r e^{jφ}; y = r sin(θ+φ) → −j r e^{jφ}
  Eigen::Vector4cd d, w;
  const std::complex<double> rd = std::polar(tp.sensors.runout_1x_d_m, tp.sensors.runout_1x_d_phase_rad);
  const std::complex<double> rn = std::polar(tp.sensors.runout_1x_nd_m, tp.sensors.runout_1x_nd_phase_rad);
  d << rd, -j * rd, rn, -j * rn;
  const double ki = tp.bearing_d.current_stiffness_n_per_a;
  const std::complex<double> ud = std::polar(tp.unbalance.d_kg_m * omega * omega / ki, tp.unbalance.d_phase_rad);
  const std::complex<double> un = std::polar(tp.unbalance.nd_kg_m * omega * omega / ki, tp.unbalance.nd_phase_rad);
  w << ud, -j * ud, un, -j * un;
  return Hd * d + Hw * w;
}
}  // namespace

TEST(Rotation, At150And300RpmStaysLevitatedAndThe1xOrbitMatchesRunoutAndUnbalance) {
  twin::RigSimParameters tp = twin_params();
  tp.sensors.runout_1x_d_m = 2.0e-6;
  tp.sensors.runout_1x_d_phase_rad = 0.3;
  tp.sensors.runout_1x_nd_m = 3.0e-6;
  tp.sensors.runout_1x_nd_phase_rad = -1.0;
  tp.unbalance.d_kg_m = 2e-4;   // deliberately large so its 1× share is visible at low speed
  tp.unbalance.nd_kg_m = 1e-4;
  tp.unbalance.nd_phase_rad = 1.2;
  bus::sim::SimBus bus(tp);
  loop::RigLoop loop(rt_test::loop_config(kMachine), bus);
  rt_test::LoopRunner run(loop);
  run.keep = false;
  const auto gains = twin_lqr();
  ASSERT_TRUE(loop.load_initial_gains(gains, rt_test::axial_gains(kMachine), 1).ok);
  ASSERT_TRUE(run.send(rt_test::command(loop::CommandType::lift)));
  ASSERT_TRUE(run.run_until(RigState::levitating, 1.0));
  for (double rpm : {150.0, 300.0}) {
    const double omega = rpm * 2.0 * M_PI / 60.0;
    loop::Command rot = rt_test::command(loop::CommandType::rotate);
    rot.speed_rad_s = omega;
    ASSERT_TRUE(run.send(rot));
    // spin up, then average three whole revolutions
    const double rev_s = 2.0 * M_PI / omega;
    run.run_s(omega / loop.config().speed_accel_rad_s2 + 0.3);
    for (int k = 0; k < 200 && loop.snapshot().sync.revolutions < 3; ++k) run.run_s(rev_s / 4);
    const loop::RuntimeSnapshot s = loop.snapshot();
    ASSERT_EQ(s.state, RigState::rotating) << "tripped: " << control::to_string(s.last_trip_cause);
    EXPECT_NEAR(s.speed_rad_s, omega, 0.03 * omega);
    ASSERT_GE(s.sync.revolutions, 3u);
    const Eigen::Vector4cd expected = expected_sync_phasors(bus.twin(), gains, omega);
    for (int i = 0; i < 4; ++i) {
      std::printf("%.0f r/min channel %d: 1x measured %.3f um, expected %.3f um (runout alone %.3f um)\n", rpm, i,
                  s.sync.amplitude_m[i] * 1e6, std::abs(expected(i)) * 1e6,
                  (i < 2 ? tp.sensors.runout_1x_d_m : tp.sensors.runout_1x_nd_m) * 1e6);
      EXPECT_NEAR(s.sync.amplitude_m[i], std::abs(expected(i)), 0.05 * std::abs(expected(i)) + 5e-9);
      EXPECT_GT(s.sync.amplitude_m[i], 0.5 * std::abs(expected(i))) << "a reading of zero must not pass";
    }
  }
  ASSERT_TRUE(run.send(rt_test::command(loop::CommandType::stop_rotation)));
  EXPECT_TRUE(run.run_until(RigState::levitating, 2.0));
}

TEST(StepV, LiftUpThroughTheThreadedRuntimeComputesMetricsFromStreamedTelemetry) {
  bus::sim::SimBus bus(twin_params());
  loop::LoopConfig cfg = rt_test::loop_config(kMachine);
  // The ring holds every sample the loop can make (max_cycles < capacity), so a consumer that falls
  // behind the virtual-fast loop on a loaded machine loses nothing; and 6 s of loop time leave the
  // 0.8 s lift-up room however late this thread gets to send the lift.
  cfg.telemetry_capacity = 1 << 17;
  loop::RigRuntime runtime(cfg, bus);
  ASSERT_TRUE(runtime.load_initial_gains(twin_lqr(), rt_test::axial_gains(kMachine), 3).ok);
  loop::StartOptions o;
  o.clock = loop::ClockKind::virtual_fast;
  o.max_cycles = 120000;  // 6 s of loop time, then the thread stops by itself
  ASSERT_TRUE(runtime.start(o).ok);
  loop::LiftupOptions lo;
  lo.duration_s = 0.8;
  const loop::LiftupResult r = loop::run_liftup_on_runtime(runtime, lo);
  runtime.stop();
  print("runtime LQR", r);
  EXPECT_TRUE(r.reached_levitation);
  for (int e = 0; e < 2; ++e) EXPECT_NEAR(r.ends[e].steady_rms_current_a, gravity_current_a(), 0.06);
  EXPECT_GE(r.simulated_time_s, lo.duration_s) << "the loop stopped before the lift-up was over";
  EXPECT_EQ(runtime.snapshot().dropped_telemetry, 0u);
  EXPECT_TRUE(r.pass) << "failures printed above";
}

// Step V on the wall clock: the threaded RigRuntime at 50 µs real time on the twin,
// LQR lift-up from the backup bearings, metrics from the streamed (measured) samples, then a
// controlled landing. The twin steps once per exchange (StepMode::on_exchange, as the server's sim
// rig), so a late wake-up on this shared 2-vCPU VM delays the rig rather than corrupting its
// physics; the supervisor's overrun rules (meant to protect a real rotor from a loss of real time)
// are widened here for the same reason, and the counts are printed rather than asserted.
TEST(StepV, WallClockLiftUpOnTheTwinMeetsTheRequirementsAndLands) {
  bus::sim::SimBus bus(twin_params(), bus::sim::StepMode::on_exchange);
  loop::LoopConfig cfg = rt_test::loop_config(kMachine);
  cfg.telemetry_capacity = 1 << 16;  // 3.3 s at 20 kHz: the whole run even if this thread stalls
  cfg.supervisor.max_overruns = cfg.supervisor.overrun_window_cycles;
  cfg.supervisor.max_missed_deadlines_in_a_row = 20000;
  loop::RigRuntime runtime(cfg, bus);
  ASSERT_TRUE(runtime.load_initial_gains(twin_lqr(), rt_test::axial_gains(kMachine), 4).ok);
  loop::StartOptions o;
  o.clock = loop::ClockKind::wall;
  o.realtime.lock_memory = false;  // a test binary; SCHED_FIFO and timer slack where permitted
  const loop::StartResult started = runtime.start(o);
  ASSERT_TRUE(started.ok) << started.error;
  if (!started.warnings.empty()) std::printf("realtime settings refused:\n%s", started.warnings.c_str());
  loop::LiftupOptions lo;
  lo.duration_s = 0.6;
  lo.steady_window_s = 0.2;
  const loop::LiftupResult r = loop::run_liftup_on_runtime(runtime, lo);
  print("wall-clock LQR", r);
  const loop::RuntimeSnapshot after_lift = runtime.snapshot();
  std::printf("  loop: %llu cycles, %llu overruns, %llu late wake-ups, max wake latency %.1f us, dropped %llu\n",
              static_cast<unsigned long long>(after_lift.cycles), static_cast<unsigned long long>(after_lift.overruns),
              static_cast<unsigned long long>(after_lift.late_wakeups), after_lift.max_wake_latency_ns * 1e-3,
              static_cast<unsigned long long>(after_lift.dropped_telemetry));
  EXPECT_TRUE(r.reached_levitation);
  EXPECT_EQ(r.trip_cause, TripCause::none);
  EXPECT_GT(r.simulated_time_s, 0.5) << "metrics cover the measured run";
  // 3.3 s of samples in the ring: dropping needs this thread stalled for longer than the whole
  // lift-up, which is a failure of the machine the test must report, not a reason to pass.
  EXPECT_EQ(after_lift.dropped_telemetry, 0u);
  EXPECT_TRUE(r.pass) << "failures printed above";
  for (int e = 0; e < 2; ++e) {
    EXPECT_LT(r.ends[e].final_error_m, 3e-6);
    EXPECT_NEAR(r.ends[e].steady_rms_current_a, gravity_current_a(), 0.06);
  }
  loop::Command land;
  land.type = loop::CommandType::land;
  const loop::SendResult sent = runtime.send(land);
  EXPECT_TRUE(sent.accepted) << sent.reason;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (runtime.snapshot().state != RigState::landed && std::chrono::steady_clock::now() < deadline) {
    rt::telemetry::Sample s;
    while (runtime.telemetry().try_pop(s)) {
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const loop::RuntimeSnapshot landed = runtime.snapshot();
  runtime.stop();
  EXPECT_EQ(landed.state, RigState::landed);
  EXPECT_EQ(landed.trips, 0u);
}
