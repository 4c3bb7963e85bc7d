// Google Benchmark: one radial controller update, one twin step, and closed-loop simulation speed
// (as a multiple of real time) of the full loop cycle on the twin and on the design model.
#include <benchmark/benchmark.h>

#include "rt/bus/design_model/design_model_bus.hpp"
#include "rt/bus/sim/sim_bus.hpp"
#include "rt/control/radial_controller.hpp"
#include "rt/loop/rig_loop.hpp"
#include "tests/support/design_fixture.hpp"

using namespace rt;

namespace {
const model::MachineParameters kMachine{};

loop::LoopConfig config() {
  loop::LoopConfig c;
  c.supervisor.clearance_m = kMachine.backup_clearance_m;
  c.supervisor.axial_clearance_m = kMachine.axial.clearance_m;
  c.telemetry_capacity = 1024;
  return c;
}

template <typename Bus>
void levitate_and_measure(benchmark::State& state, Bus& bus) {
  loop::RigLoop loop(config(), bus);
  loop.load_initial_gains(rt_test::radial_gains(kMachine, design::DesignMethod::lqr), rt_test::axial_gains(kMachine), 1);
  loop::VirtualClock clock(kMachine.sample_time_s);
  clock.start();
  loop::Command lift;
  lift.type = loop::CommandType::lift;
  loop.commands().try_push(lift);
  telemetry::Sample s;
  for (int k = 0; k < 8000; ++k) {  // 0.4 s: lifted and levitating
    loop.cycle(clock.wait_next());
    while (loop.telemetry().try_pop(s)) {
    }
  }
  if (loop.state() != control::RigState::levitating) state.SkipWithError("did not levitate");
  for (auto _ : state) {
    loop.cycle(clock.wait_next());
    while (loop.telemetry().try_pop(s)) {
    }
  }
  // simulated seconds per wall-clock second = multiple of real time
  state.counters["x_real_time"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * kMachine.sample_time_s, benchmark::Counter::kIsRate);
}
}  // namespace

static void BM_RadialControllerUpdate(benchmark::State& state) {
  control::RadialController ctl;
  ctl.load(rt_test::radial_gains(kMachine, design::DesignMethod::lqr, 4.0));
  control::RadialVector y, r = control::RadialVector::Zero(), u = control::RadialVector::Zero();
  y << 1e-6, -2e-6, 0.5e-6, 1e-6;
  for (auto _ : state) {
    u = ctl.update(y, r, u);
    benchmark::DoNotOptimize(u.data());
    y(0) = -y(0);
  }
}
BENCHMARK(BM_RadialControllerUpdate);

static void BM_TwinStepViaSimBus(benchmark::State& state) {
  bus::sim::SimBus bus(twin::RigSimParameters{});
  bus::ProcessOutputs out{};
  bus::ProcessInputs in{};
  for (auto _ : state) {
    bus.exchange(out, in);
    benchmark::DoNotOptimize(in.sensors.position_nm[0]);
  }
}
BENCHMARK(BM_TwinStepViaSimBus);

static void BM_ClosedLoopCycleOnTwin(benchmark::State& state) {
  bus::sim::SimBus bus(twin::RigSimParameters{});
  levitate_and_measure(state, bus);
}
BENCHMARK(BM_ClosedLoopCycleOnTwin)->MinTime(1.0);

static void BM_ClosedLoopCycleOnDesignModel(benchmark::State& state) {
  bus::DesignModelBus bus(bus::DesignModelBusConfig{});
  levitate_and_measure(state, bus);
}
BENCHMARK(BM_ClosedLoopCycleOnDesignModel)->MinTime(1.0);

BENCHMARK_MAIN();
