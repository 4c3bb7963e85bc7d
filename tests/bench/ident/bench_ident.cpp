// Time of the full default identification plans (1–750 Hz, 36 log points, four radial inputs): the
// stepped sine (adaptive amplitude, coherence-driven averaging) and the multisine, on the twin in
// virtual time, next to the rig time the same plan takes at 20 kHz. Also the estimation + fit +
// retune chain on the stepped sine's result.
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

/// One run of `plan` (compiled into its session) on the offset truth, lifted with the default rigid
/// design outside the timing; the run's rig time, nominal length and points as counters, its records
/// into `records` if given.
template <class Session, class Plan, class Compile>
void time_identification(benchmark::State& state, const Plan& plan, Compile compile,
                         std::vector<excite::PointRecord>* records = nullptr) {
  for (auto _ : state) {
    state.PauseTiming();
    const auto machine = test_support::model_machine();
    test_support::TwinRig rig(test_support::offset_truth(machine), machine);
    rig.levitate(0.5);
    Session session(compile(plan, 50e-6));
    state.ResumeTiming();
    const auto out = ident::run_identification_virtual(*rig.loop, rig.clock, session);
    state.counters["rig_time_s"] = out.rig_time_s;
    state.counters["planned_rig_time_s"] = session.nominal_duration_s();
    state.counters["points"] = static_cast<double>(out.records.size());
    state.counters["completed"] = out.status == excite::RunStatus::completed ? 1.0 : 0.0;
    if (records) *records = out.records;
  }
}
}  // namespace

// The stepped sine's default plan; its records feed BM_EstimateFitRetune.
static void BM_FullIdentificationVirtualTime(benchmark::State& state) {
  time_identification<ident::SteppedSineSession>(state, excite::SteppedSinePlan{},
                                                 [](const auto& p, double ts) { return excite::compile_plan(p, ts); }, &g_records);
}
BENCHMARK(BM_FullIdentificationVirtualTime)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// The multisine's default plan on the same twin: rig time, and the CPU its generator, the loop and its
// off-cycle analysis (tables, shaping, FFTs of every recorded period) cost together.
static void BM_MultisineVirtualTime(benchmark::State& state) {
  time_identification<ident::MultisineSession>(state, excite::MultisinePlan{},
                                               [](const auto& p, double ts) { return excite::compile_multisine_plan(p, ts); });
}
BENCHMARK(BM_MultisineVirtualTime)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

static void BM_EstimateFitRetune(benchmark::State& state) {
  if (g_records.empty()) {
    state.SkipWithError("run BM_FullIdentificationVirtualTime first");
    return;
  }
  for (auto _ : state) {
    const auto est = ident::estimate_frf(g_records);
    const auto mode = ident::estimate_first_mode(est.radial);
    auto start = ident::flexible_parameters_from_machine(test_support::model_machine(), 1);
    if (mode.found) start.bending_frequency_hz = mode.frequency_hz;
    const auto fit = ident::fit_model(est.radial, start);
    const auto r = ident::retune_lqr(fit.model);
    benchmark::DoNotOptimize(r.worst_peak);
    state.counters["fit_iterations"] = fit.iterations;
  }
}
BENCHMARK(BM_EstimateFitRetune)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
