// The side-by-side comparison of the two identification methods in docs/ident.md: on three twins
// (config/rig-sim.json with the model's rigid-body data; that with K_x, K_i +6 % and the mode +8 %;
// and −6 % / −8 %), each lifted with the default rigid design, the stepped sine and the multisine
// with their default plans and the dense second pass around the mode, judged against the twin's
// linearisation and parameters. Virtual time: rig time is the run's length on a rig at 20 kHz, wall
// time what this machine took (per wall second; the load average is printed).
//
//   cmake --build build/release --target bench_identification_methods
//   (cd <source dir> && build/release/tests/bench/ident/bench_identification_methods)
#include <cstdio>
#include <fstream>
#include <string>

#include "tests/integration/ident/ident_flow.hpp"

using namespace rt;

namespace {


std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string one, five, fifteen;
  f >> one >> five >> fifteen;
  return one + " " + five + " " + fifteen;
}

template <class Plan>
void row(const char* twin_name, const char* method, const twin::RigSimParameters& truth, const model::MachineParameters& machine,
         const Plan& plan) {
  test_support::TwinRig rig(truth, machine);
  rig.levitate(0.5);
  const test_support::FlowResult run = test_support::identify_with_refinement(rig, plan);
  if (!run.finished) {
    std::printf("| %s | %s | did not finish: %s |\n", twin_name, method, run.detail.c_str());
    return;
  }
  const test_support::FrfError frf = test_support::frf_error(run.frf, rig.bus->twin());
  const test_support::FitErrors e = test_support::fit_errors(run.frf, machine, truth);
  std::printf("| %s | %s | %.1f | %.2f | %.2f / %.1f | %+.2f / %+.2f | %+.2f / %+.2f | %+.3f | %.2f | %zu (%zu f) |\n", twin_name,
              method, run.rig_time_s, run.wall_time_s, frf.worst_db, frf.worst_deg, 100 * e.kx[0], 100 * e.kx[1], 100 * e.ki[0],
              100 * e.ki[1], 100 * e.frequency, run.peak_current_a, run.records.size(), run.frf.radial.size());
  std::fflush(stdout);
}

}  // namespace

int main() {
  const model::MachineParameters machine = test_support::model_machine();
  const twin::RigSimParameters base = test_support::rig_sim_with_model_rotor(machine);
  std::printf("load average before: %s\n\n", load_average().c_str());
  std::printf("| twin | method | rig time s | wall time s | FRF worst dB / deg (10-750 Hz) | K_x D / ND %% | K_i D / ND %% | "
              "mode %% | peak current A | records (frequencies) |\n|---|---|---|---|---|---|---|---|---|---|\n");
  const struct {
    const char* name;
    twin::RigSimParameters truth;
  } twins[] = {{"default", base}, {"+6 % K, +8 % mode", test_support::scaled_truth(base, 1.06, 1.08)}, {"-6 % K, -8 % mode", test_support::scaled_truth(base, 0.94, 0.92)}};
  for (const auto& t : twins) {
    row(t.name, "stepped sine", t.truth, machine, excite::SteppedSinePlan{});
    row(t.name, "multisine", t.truth, machine, excite::MultisinePlan{});
  }
  std::printf("\nload average after: %s\n", load_average().c_str());
  return 0;
}
