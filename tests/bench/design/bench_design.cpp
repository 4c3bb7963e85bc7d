// Design and per-cycle controller cost. Run: build-*/tests/bench/design/bench_design
#include <benchmark/benchmark.h>

#include "rt/control/gain_set.hpp"
#include "rt/design/gain_set_conversion.hpp"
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

/// One controller cycle as the loop runs it, on the runtime gain-set types (bounded, no heap):
///   u = −K x̂ − K_I x_I;  x_I += g (y − r);  x̂ = Φ x̂ + Γ u + L (y − C x̂)
void BM_ControllerUpdateBoundedGainSet(benchmark::State& state) {
  const auto design = rt::design::design_radial(kTable1, rt::design::default_request(kTable1, rt::design::DesignMethod::lqr));
  const rt::control::RadialGainSet set = rt::design::to_radial_gain_set(design);
  rt::control::BoundedVector x_hat = rt::control::BoundedVector::Zero(set.n_states);
  rt::control::BoundedVector next = rt::control::BoundedVector::Zero(set.n_states);
  Eigen::Vector4d x_i = Eigen::Vector4d::Zero();
  Eigen::Vector4d y(1e-6, -2e-6, 0.5e-6, 1e-6), r = Eigen::Vector4d::Zero();
  for (auto _ : state) {
    const Eigen::Vector4d u = -(set.k * x_hat) - set.k_i * x_i;
    x_i.noalias() += set.integrator_gain_s * (y - r);
    const Eigen::Vector4d innovation = y - set.c * x_hat;
    next.noalias() = set.phi * x_hat;
    next.noalias() += set.gamma * u;
    next.noalias() += set.l * innovation;
    x_hat.swap(next);
    benchmark::DoNotOptimize(u.data());
    y(0) = -y(0);  // keep the input changing
  }
}
BENCHMARK(BM_ControllerUpdateBoundedGainSet);

/// Same arithmetic with compile-time 12-state matrices, the lower bound for this loop.
void BM_ControllerUpdateFixed12(benchmark::State& state) {
  const auto design = rt::design::design_radial(kTable1, rt::design::default_request(kTable1, rt::design::DesignMethod::lqr));
  const Eigen::Matrix<double, 12, 12> phi = design.discrete.phi;
  const Eigen::Matrix<double, 12, 4> gamma = design.discrete.gamma, l = design.l;
  const Eigen::Matrix<double, 4, 12> c = design.discrete.c, k = design.k;
  const Eigen::Matrix4d k_i = design.k_i;
  Eigen::Matrix<double, 12, 1> x_hat = Eigen::Matrix<double, 12, 1>::Zero();
  Eigen::Vector4d x_i = Eigen::Vector4d::Zero(), y(1e-6, -2e-6, 0.5e-6, 1e-6);
  for (auto _ : state) {
    const Eigen::Vector4d u = -(k * x_hat) - k_i * x_i;
    x_i += y;
    x_hat = phi * x_hat + gamma * u + l * (y - c * x_hat);
    benchmark::DoNotOptimize(u.data());
    y(0) = -y(0);
  }
}
BENCHMARK(BM_ControllerUpdateFixed12);

}  // namespace

BENCHMARK_MAIN();
