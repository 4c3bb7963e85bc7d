// Wall time of the full default identification plan (1–750 Hz, 36 log points, four radial inputs,
// adaptive amplitude, coherence-driven averaging) on the twin in virtual time, next to the rig time
// the same plan takes at 20 kHz. Also the estimation + fit + retune chain on its result.
#include <benchmark/benchmark.h>

#include "rt/ident/frf.hpp"
#include "rt/ident/identification_run.hpp"
#include "rt/ident/mode_estimate.hpp"
#include "rt/ident/parameter_fit.hpp"
#include "rt/ident/retune.hpp"
#include "tests/support/twin_rig.hpp"

using namespace rt;

namespace {
std::vector<excite::PointRecord> g_records;
}

static void BM_FullIdentificationVirtualTime(benchmark::State& state) {
  for (auto _ : state) {
    state.PauseTiming();
    test_support::TwinRig rig(test_support::rig_truth());
    rig.levitate(0.5);
    ident::ExcitationSession session(excite::compile_plan(excite::SteppedSinePlan{}, 50e-6));
    state.ResumeTiming();
    const auto out = ident::run_identification_virtual(*rig.loop, rig.clock, session);
    state.counters["rig_time_s"] = out.rig_time_s;
    state.counters["planned_rig_time_s"] = session.generator().schedule().nominal_duration_s();
    state.counters["points"] = static_cast<double>(out.records.size());
    state.counters["completed"] = out.status == excite::RunStatus::completed ? 1.0 : 0.0;
    g_records = out.records;
  }
}
BENCHMARK(BM_FullIdentificationVirtualTime)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

static void BM_EstimateFitRetune(benchmark::State& state) {
  if (g_records.empty()) {
    state.SkipWithError("run BM_FullIdentificationVirtualTime first");
    return;
  }
  for (auto _ : state) {
    const auto est = ident::estimate_frf(g_records);
    const auto mode = ident::estimate_first_mode(est.radial);
    auto start = ident::flexible_parameters_from_machine(model::MachineParameters{}, 1);
    if (mode.found) start.bending_frequency_hz = mode.frequency_hz;
    const auto fit = ident::fit_model(est.radial, start);
    const auto r = ident::retune_lqr(fit.model);
    benchmark::DoNotOptimize(r.worst_peak);
    state.counters["fit_iterations"] = fit.iterations;
  }
}
BENCHMARK(BM_EstimateFitRetune)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
