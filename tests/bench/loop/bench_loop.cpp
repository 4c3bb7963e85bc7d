// Google Benchmark: one radial controller update (the shipped RadialController::update), one twin
// step, and closed-loop simulation speed of the full loop cycle on the twin of config/rig-sim.json
// (the server's sim rig) and on the design model: simulated seconds per CPU second, and with
// /wall per wall second (what a user waits for; it depends on the machine's load).
#include <benchmark/benchmark.h>

#include "rt/bus/design_model/design_model_bus.hpp"
#include "rt/bus/sim/sim_bus.hpp"
#include "rt/control/radial_controller.hpp"
#include "rt/loop/rig_loop.hpp"
#include "config/loader/rig_sim_config.hpp"
#include "tests/support/design_fixture.hpp"

using namespace rt;

namespace {
const model::MachineParameters kMachine{};

/// The twin the server's sim rig runs: config/rig-sim.json.
twin::RigSimParameters rig_sim() { return cfg::load_rig_sim_config(BC_CONFIG_DIR "/rig-sim.json"); }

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
  if (loop.state() != control::RigState::levitating) {
    state.SkipWithError("did not levitate");
    return;
  }
  for (auto _ : state) {
    loop.cycle(clock.wait_next());
    while (loop.telemetry().try_pop(s)) {
    }
  }
  // A figure for a loop that fell off during timing would time the touchdown, not levitation.
  if (loop.state() != control::RigState::levitating) {
    state.SkipWithError("left levitation while timed");
    return;
  }
  // Simulated seconds per second of the benchmark's time base: CPU time, or wall time with
  // UseRealTime() (the /wall variants).
  state.counters[state.range(0) == 0 ? "sim_s_per_cpu_s" : "sim_s_per_wall_s"] =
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
  bus::sim::SimBus bus(rig_sim());
  bus::ProcessOutputs out{};
  bus::ProcessInputs in{};
  for (auto _ : state) {
    bus.exchange(out, in);
    benchmark::DoNotOptimize(in.sensors.position_nm[0]);
  }
}
BENCHMARK(BM_TwinStepViaSimBus);

static void BM_ClosedLoopCycleOnTwin(benchmark::State& state) {
  bus::sim::SimBus bus(rig_sim());
  levitate_and_measure(state, bus);
}
BENCHMARK(BM_ClosedLoopCycleOnTwin)->Arg(0)->MinTime(1.0);
BENCHMARK(BM_ClosedLoopCycleOnTwin)->Arg(1)->MinTime(1.0)->UseRealTime()->Name("BM_ClosedLoopCycleOnTwin/wall");

static void BM_ClosedLoopCycleOnDesignModel(benchmark::State& state) {
  bus::DesignModelBus bus(bus::DesignModelBusConfig{});
  levitate_and_measure(state, bus);
}
BENCHMARK(BM_ClosedLoopCycleOnDesignModel)->Arg(0)->MinTime(1.0);
BENCHMARK(BM_ClosedLoopCycleOnDesignModel)->Arg(1)->MinTime(1.0)->UseRealTime()->Name("BM_ClosedLoopCycleOnDesignModel/wall");

BENCHMARK_MAIN();
