// The orthogonal multisine's measured goal on the digital twin (virtual time, fixed seed, lifted with
// the default rigid design): on three truths — config/rig-sim.json with the model's rigid-body data,
// and that with K_x, K_i and the bending mode 6 % and 8 % up, and down — the FRF within 1 dB / 5° of
// the twin's linearisation over 10–750 Hz, the fit (mass held at the model's) within 1 % in K_x, K_i
// per bearing and 0.5 % in the mode, every excited cycle inside the current envelope, no nonlinear
// distortion above the noise; on the first, at most a third of the stepped sine's rig time for the
// same grid. And where the twin is made nonlinear — a drive that saturates its voltage, backup rings
// within reach — the distortion lines say so.
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "tests/integration/ident/ident_flow.hpp"

using namespace rt;

namespace {


void report(const char* twin_name, const test_support::FlowResult& run, const test_support::FrfError& frf,
            const test_support::FitErrors& e) {
  std::printf("%s multisine: %zu records, rig %.1f s, wall %.2f s, peak current %.2f A, peak |y| %.1f um\n", twin_name,
              run.records.size(), run.rig_time_s, run.wall_time_s, run.peak_current_a, run.peak_displacement_m * 1e6);
  std::printf("  FRF vs twin: %d element-points, worst %.3f dB (%.1f Hz), %.3f deg (%.1f Hz, G%d%d, coherence %.4f, %.2f of the diagonal)\n",
              frf.element_points, frf.worst_db, frf.worst_db_hz, frf.worst_deg, frf.worst_deg_hz, frf.worst_deg_element[0],
              frf.worst_deg_element[1], frf.worst_deg_coherence, frf.worst_deg_relative_size);
  std::printf("  fit: K_x %+.3f / %+.3f %%, K_i %+.3f / %+.3f %%, mode %+.3f %%, zeta %+.1f %%\n", 100 * e.kx[0],
              100 * e.kx[1], 100 * e.ki[0], 100 * e.ki[1], 100 * e.frequency, 100 * e.damping);
  if (run.distortion) std::printf("  %s\n", run.distortion->summary.c_str());
}

void expect_goal(const char* twin_name, const twin::RigSimParameters& truth, double* rig_time_s = nullptr) {
  const model::MachineParameters machine = test_support::model_machine();
  test_support::TwinRig rig(truth, machine);
  rig.levitate(0.5);
  const excite::MultisinePlan plan;
  const test_support::FlowResult run = test_support::identify_with_refinement(rig, plan);
  ASSERT_TRUE(run.finished) << twin_name << ": " << run.detail;
  EXPECT_EQ(rig.loop->state(), control::RigState::levitating) << twin_name;
  const test_support::FrfError frf = test_support::frf_error(run.frf, rig.bus->twin());
  const test_support::FitErrors e = test_support::fit_errors(run.frf, machine, truth);
  report(twin_name, run, frf, e);
  EXPECT_GT(frf.element_points, 200) << twin_name;
  EXPECT_LT(frf.worst_db, 1.0) << twin_name;
  EXPECT_LT(frf.worst_deg, 5.0) << twin_name;
  EXPECT_EQ(frf.unflagged_outliers, 0) << twin_name;
  for (int end = 0; end < 2; ++end) {
    EXPECT_LT(std::abs(e.kx[end]), 0.01) << twin_name << " K_x end " << end;
    EXPECT_LT(std::abs(e.ki[end]), 0.01) << twin_name << " K_i end " << end;
  }
  EXPECT_LT(std::abs(e.frequency), 0.005) << twin_name;
  EXPECT_LT(std::abs(e.damping), 0.05) << twin_name;
  EXPECT_LE(run.peak_current_a, plan.current_limit_a) << twin_name;
  ASSERT_TRUE(run.distortion.has_value());
  EXPECT_FALSE(run.distortion->odd_shows || run.distortion->even_shows) << twin_name << ": " << run.distortion->summary;
  if (rig_time_s) *rig_time_s = run.rig_time_s;
}

}  // namespace

TEST(IdentifyTwinMultisine, DefaultTwinInAThirdOfTheSteppedSinesRigTime) {
  const model::MachineParameters machine = test_support::model_machine();
  const twin::RigSimParameters truth = test_support::rig_sim_with_model_rotor(machine);
  double multisine_rig_s = 0.0;
  expect_goal("default", truth, &multisine_rig_s);
  // The stepped sine on the same twin and grid (the default plan with its refinement).
  test_support::TwinRig rig(truth, machine);
  rig.levitate(0.5);
  const test_support::FlowResult stepped = test_support::identify_with_refinement(rig, excite::SteppedSinePlan{});
  ASSERT_TRUE(stepped.finished) << stepped.detail;
  std::printf("default stepped sine: %zu points, rig %.1f s, wall %.2f s: multisine / stepped sine rig time %.3f\n",
              stepped.records.size(), stepped.rig_time_s, stepped.wall_time_s, multisine_rig_s / stepped.rig_time_s);
  EXPECT_LE(multisine_rig_s, stepped.rig_time_s / 3.0);
}

TEST(IdentifyTwinMultisine, StiffnessesAndModeSixAndEightPercentUp) {
  const model::MachineParameters machine = test_support::model_machine();
  expect_goal("+6 % K, +8 % mode", test_support::scaled_truth(test_support::rig_sim_with_model_rotor(machine), 1.06, 1.08));
}

TEST(IdentifyTwinMultisine, StiffnessesAndModeSixAndEightPercentDown) {
  const model::MachineParameters machine = test_support::model_machine();
  expect_goal("-6 % K, -8 % mode", test_support::scaled_truth(test_support::rig_sim_with_model_rotor(machine), 0.94, 0.92));
}

namespace {
excite::DistortionReport sweep_distortion(const twin::RigSimParameters& truth) {
  const model::MachineParameters machine = test_support::model_machine();
  test_support::TwinRig rig(truth, machine);
  rig.levitate(0.5);
  const ident::IdentificationOutcome out = test_support::run_multisine(rig, excite::MultisinePlan{});
  EXPECT_EQ(out.status, excite::RunStatus::completed) << excite::describe(out.abort_at, out.abort_reason) << out.stop_detail;
  EXPECT_TRUE(out.distortion.has_value());
  return out.distortion.value_or(excite::DistortionReport{});
}
}  // namespace

// Voltage saturation: at 20 V the drives cannot drive the upper lines' currents (ωL ≈ 16 V/A at 750 Hz).
TEST(IdentifyTwinMultisine, DriveVoltageSaturationShowsAsNonlinearDistortion) {
  twin::RigSimParameters truth = test_support::rig_sim_with_model_rotor(test_support::model_machine());
  truth.levitation_drive.voltage_limit_v = 20.0;
  const excite::DistortionReport nl = sweep_distortion(truth);
  std::printf("voltage-limited drives: %s\n", nl.summary.c_str());
  EXPECT_TRUE(nl.odd_shows || nl.even_shows) << nl.summary;
}

// Contact: backup rings 5 µm from the centre, within reach of the excitation's orbit.
TEST(IdentifyTwinMultisine, BackupBearingContactShowsAsNonlinearDistortion) {
  twin::RigSimParameters truth = test_support::rig_sim_with_model_rotor(test_support::model_machine());
  truth.backup.radial_clearance_m = 5e-6;
  const excite::DistortionReport nl = sweep_distortion(truth);
  std::printf("backup rings within reach: %s\n", nl.summary.c_str());
  EXPECT_TRUE(nl.odd_shows || nl.even_shows) << nl.summary;
}

