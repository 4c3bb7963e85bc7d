// Design cost (the per-cycle controller update is timed on the shipped class in bench_loop).
// Run: build-*/tests/bench/design/bench_design
#include <benchmark/benchmark.h>

#include "rt/design/radial_design.hpp"

namespace {

const rt::model::MachineParameters kTable1{};

void BM_LqrAndObserverDesign(benchmark::State& state) {
  const auto request = rt::design::default_request(kTable1, rt::design::DesignMethod::lqr);
  for (auto _ : state) benchmark::DoNotOptimize(rt::design::design_radial(kTable1, request));
}
BENCHMARK(BM_LqrAndObserverDesign)->Unit(benchmark::kMillisecond);

void BM_PolePlacementDesignPaperChoice(benchmark::State& state) {
  const auto request = rt::design::default_request(kTable1, rt::design::DesignMethod::pole_placement);
  for (auto _ : state) benchmark::DoNotOptimize(rt::design::design_radial(kTable1, request));
}
BENCHMARK(BM_PolePlacementDesignPaperChoice)->Unit(benchmark::kMillisecond);

void BM_PolePlacementDesignDistinct(benchmark::State& state) {
  auto request = rt::design::default_request(kTable1, rt::design::DesignMethod::pole_placement);
  for (int i = 0; i < 16; ++i) request.requested_poles.emplace_back(0.9875 - 0.0015 * i, 0.0);
  for (auto _ : state) benchmark::DoNotOptimize(rt::design::design_radial(kTable1, request));
}
BENCHMARK(BM_PolePlacementDesignDistinct)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
