#pragma once
// Closed-loop fixtures for the realtime integration tests: the loop on the twin (SimBus) or on the
// design model, gain sets from the project's own designs for the Table 1 machine.
#include <cmath>
#include <vector>

#include "rt/bus/design_model/design_model_bus.hpp"
#include "rt/bus/sim/sim_bus.hpp"
#include "rt/loop/rig_loop.hpp"
#include "rt/twin/rig_sim_parameters.hpp"
#include "tests/support/design_fixture.hpp"

namespace rt_test {

inline rt::loop::LoopConfig loop_config(const rt::model::MachineParameters& m) {
  rt::loop::LoopConfig c;
  c.supervisor.clearance_m = m.backup_clearance_m;
  c.supervisor.axial_clearance_m = m.axial.clearance_m;
  c.telemetry_capacity = 4096;
  return c;
}

/// Drives a RigLoop in virtual time and keeps the samples.
struct LoopRunner {
  rt::loop::RigLoop& loop;
  rt::loop::VirtualClock clock;
  std::vector<rt::telemetry::Sample> samples;
  bool keep = true;
  explicit LoopRunner(rt::loop::RigLoop& l) : loop(l), clock(l.config().sample_time_s) { clock.start(); }
  void run_s(double seconds) {
    const long n = std::lround(seconds / loop.config().sample_time_s);
    rt::telemetry::Sample s;
    for (long k = 0; k < n; ++k) {
      loop.cycle(clock.wait_next());
      while (loop.telemetry().try_pop(s))
        if (keep) samples.push_back(s);
    }
  }
  /// Sends a command, runs one cycle, returns the verdict (reason in *why).
  bool send(const rt::loop::Command& c, const char** why = nullptr) {
    loop.commands().try_push(c);
    run_s(loop.config().sample_time_s);
    rt::loop::CommandResult r;
    bool ok = false;
    while (loop.results().try_pop(r)) {
      ok = r.accepted;
      if (why) *why = r.reason;
    }
    return ok;
  }
  bool run_until(rt::control::RigState state, double max_s) {
    const double step = 0.005;
    for (double t = 0; t < max_s; t += step) {
      if (loop.state() == state) return true;
      run_s(step);
    }
    return loop.state() == state;
  }
};

inline rt::loop::Command command(rt::loop::CommandType type) {
  rt::loop::Command c;
  c.type = type;
  return c;
}

}  // namespace rt_test
