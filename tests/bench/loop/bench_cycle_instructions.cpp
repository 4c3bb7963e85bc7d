// Instruction-count driver for the closed loop on the twin. CPU time on the shared
// development VM is noisy; callgrind's instruction count is repeatable under load:
//   valgrind --tool=callgrind --instr-atstart=no build-realtime/tests/bench/loop/bench_cycle_instructions 20000
//   valgrind --tool=callgrind --instr-atstart=no build-realtime/tests/bench/loop/bench_cycle_instructions 20000 landed
// Lifts with the default LQR design (or stays landed on the backup bearings), runs 8000 cycles, then
// counts only the next N cycles. Outside valgrind the macros do nothing and it just runs.
#include <valgrind/callgrind.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "rt/bus/sim/sim_bus.hpp"
#include "rt/loop/rig_loop.hpp"
#include "tests/support/design_fixture.hpp"

int main(int argc, char** argv) {
  using namespace rt;
  const model::MachineParameters machine{};
  const long cycles = argc > 1 ? std::atol(argv[1]) : 20000;
  const bool landed = argc > 2 && std::strcmp(argv[2], "landed") == 0;
  bus::sim::SimBus bus(twin::RigSimParameters{});
  loop::LoopConfig config;
  config.supervisor.clearance_m = machine.backup_clearance_m;
  config.supervisor.axial_clearance_m = machine.axial.clearance_m;
  config.telemetry_capacity = 1024;
  loop::RigLoop loop(config, bus);
  loop.load_initial_gains(rt_test::radial_gains(machine, design::DesignMethod::lqr), rt_test::axial_gains(machine), 1);
  loop::VirtualClock clock(machine.sample_time_s);
  clock.start();
  loop::Command lift;
  lift.type = loop::CommandType::lift;
  if (!landed) loop.commands().try_push(lift);
  telemetry::Sample sample;
  auto run = [&](long n) {
    for (long k = 0; k < n; ++k) {
      loop.cycle(clock.wait_next());
      while (loop.telemetry().try_pop(sample)) {
      }
    }
  };
  run(8000);
  CALLGRIND_START_INSTRUMENTATION;
  run(cycles);
  CALLGRIND_STOP_INSTRUMENTATION;
  std::printf("%ld cycles counted, state %s\n", cycles, control::to_string(loop.state()));
  return 0;
}
