// One twin step (50 µs of rig time): free (no contact) and resting in contact on the backup bearings.
#include <benchmark/benchmark.h>

#include "rt/bus/sim/sim_bus.hpp"
#include "rt/twin/digital_twin.hpp"

namespace {

rt::bus::ProcessOutputs enabled_outputs() {
  rt::bus::ProcessOutputs out{};
  for (auto& d : out.drives) d.controlword = rt::bus::controlword::enable_operation;
  out.drives[1].current_ref_b_ma = 1970;
  out.drives[2].current_ref_b_ma = 1970;
  return out;
}

void power_up(rt::twin::DigitalTwin& twin, rt::bus::ProcessOutputs& out) {
  for (std::uint16_t c : {rt::bus::controlword::shutdown, rt::bus::controlword::switch_on,
                          rt::bus::controlword::enable_operation}) {
    for (auto& d : out.drives) d.controlword = c;
    twin.apply_outputs(out);
    twin.step();
  }
}

// Free flight: no magnetic stiffness and no gravity, so the rotor floats at the centre forever
// and every step takes the non-contact path (dense 12×12 exact update, drives, sensors, noise).
void BM_TwinStepFree(benchmark::State& state) {
  rt::twin::RigSimParameters p;
  p.simulation.start_on_backup_bearings = false;
  p.rotor.gravity_m_per_s2 = 0.0;
  p.bearing_d.position_stiffness_n_per_m = p.bearing_nd.position_stiffness_n_per_m = 0.0;
  p.axial.position_stiffness_n_per_m = 0.0;
  rt::twin::DigitalTwin twin(p);
  auto out = enabled_outputs();
  out.drives[1].current_ref_b_ma = out.drives[2].current_ref_b_ma = 0;
  power_up(twin, out);
  for (auto _ : state) {
    twin.apply_outputs(out);
    twin.step();
    benchmark::DoNotOptimize(twin.inputs());
  }
  if (twin.forces().in_contact) state.SkipWithError("rotor touched down: not the free path");
  state.counters["rig_time_per_wall_time"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * p.simulation.cycle_time_s,
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TwinStepFree);

// Resting on the backup bearings (radial and axial contact micro-steps every sample).
void BM_TwinStepInContact(benchmark::State& state) {
  rt::twin::RigSimParameters p;
  rt::twin::DigitalTwin twin(p);
  auto out = enabled_outputs();
  out.drives[1].current_ref_b_ma = out.drives[2].current_ref_b_ma = 0;
  power_up(twin, out);
  for (auto _ : state) {
    twin.apply_outputs(out);
    twin.step();
    benchmark::DoNotOptimize(twin.inputs());
  }
  if (!twin.forces().in_contact) state.SkipWithError("rotor not in contact");
  state.counters["rig_time_per_wall_time"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * p.simulation.cycle_time_s,
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TwinStepInContact);

// One SimBus exchange (free path): the cost the loop pays per cycle for the simulated rig.
void BM_SimBusExchangeFree(benchmark::State& state) {
  rt::twin::RigSimParameters p;
  p.simulation.start_on_backup_bearings = false;
  p.rotor.gravity_m_per_s2 = 0.0;
  p.bearing_d.position_stiffness_n_per_m = p.bearing_nd.position_stiffness_n_per_m = 0.0;
  p.axial.position_stiffness_n_per_m = 0.0;
  rt::bus::sim::SimBus bus(p);
  auto out = enabled_outputs();
  out.drives[1].current_ref_b_ma = out.drives[2].current_ref_b_ma = 0;
  rt::bus::ProcessInputs in{};
  for (std::uint16_t c : {rt::bus::controlword::shutdown, rt::bus::controlword::switch_on}) {
    for (auto& d : out.drives) d.controlword = c;
    bus.exchange(out, in);
  }
  for (auto& d : out.drives) d.controlword = rt::bus::controlword::enable_operation;
  for (auto _ : state) {
    benchmark::DoNotOptimize(bus.exchange(out, in));
  }
}
BENCHMARK(BM_SimBusExchangeFree);

}  // namespace

BENCHMARK_MAIN();
