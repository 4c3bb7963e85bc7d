#pragma once
/// Test fixture: the digital twin behind a SimBus, the loop with the Table 1 design (LQR, observer,
/// axial PID), lifted to levitation in virtual time. The identification code under test only sees
/// the loop; the tests read the twin's truth to judge it.

#include <memory>
#include <stdexcept>
#include <string>

#include "rt/bus/sim/sim_bus.hpp"
#include "rt/control/gain_set.hpp"
#include "rt/design/axial_pid.hpp"
#include "rt/design/gain_set_conversion.hpp"
#include "rt/design/radial_design.hpp"
#include "rt/loop/cycle_clock.hpp"
#include "rt/loop/rig_loop.hpp"
#include "rt/model/machine_parameters.hpp"
#include "rt/ident/retune.hpp"

namespace test_support {

/// The twin's truth: Table 1 with K_x, K_i a few percent off (as config/rig-sim.json intends).
inline rt::twin::RigSimParameters rig_truth() {
  rt::twin::RigSimParameters p;
  p.bearing_d.position_stiffness_n_per_m = 672e3 * 1.04;
  p.bearing_nd.position_stiffness_n_per_m = 672e3 * 0.97;
  p.bearing_d.current_stiffness_n_per_a = 29.0 * 0.96;
  p.bearing_nd.current_stiffness_n_per_a = 29.0 * 1.03;
  p.simulation.seed = 7;
  return p;
}

struct TwinRig {
  rt::model::MachineParameters machine{};   // what the operator believes (Table 1)
  std::unique_ptr<rt::bus::sim::SimBus> bus;
  std::unique_ptr<rt::loop::RigLoop> loop;
  rt::loop::VirtualClock clock{50e-6};
  rt::control::RadialGainSet radial{};
  rt::control::AxialPidGains axial{};

  explicit TwinRig(const rt::twin::RigSimParameters& truth) {
    bus = std::make_unique<rt::bus::sim::SimBus>(truth);
    rt::loop::LoopConfig cfg;
    cfg.supervisor.clearance_m = machine.backup_clearance_m;
    cfg.supervisor.axial_clearance_m = machine.axial.clearance_m;
    cfg.telemetry_capacity = 256;
    loop = std::make_unique<rt::loop::RigLoop>(cfg, *bus);
    // Initial controller: LQR on the Table 1 model with a guessed bending mode (ident::retune_lqr).
    // (The rigid-model design of rt/design does not levitate the twin with its 600 Hz mode.)
    radial = rt::ident::retune_lqr(rt::ident::flexible_parameters_from_machine(machine, 1)).gains;
    axial = rt::design::to_axial_pid_gains(rt::design::design_axial_pid(machine.axial), machine.sample_time_s);
    const auto check = loop->load_initial_gains(radial, axial, 1);
    if (!check.ok) throw std::runtime_error(std::string("gains rejected: ") + check.reason);
    clock.start();
  }

  void run(double seconds) {
    rt::telemetry::Sample s;
    rt::loop::CommandResult r;
    rt::loop::Event e;
    const auto n = static_cast<long>(seconds / 50e-6);
    for (long k = 0; k < n; ++k) {
      loop->cycle(clock.wait_next());
      while (loop->telemetry().try_pop(s)) {
      }
      while (loop->results().try_pop(r)) {
      }
      while (loop->events().try_pop(e)) {
      }
    }
  }

  /// Lifts and waits `settle_s` in levitation; throws if it does not levitate.
  void levitate(double settle_s = 0.5) {
    run(0.01);
    rt::loop::Command lift;
    lift.type = rt::loop::CommandType::lift;
    lift.profile = rt::control::LiftProfile::step;
    loop->commands().try_push(lift);
    loop->cycle(clock.wait_next());
    rt::loop::CommandResult verdict;
    while (loop->results().try_pop(verdict)) {
      if (!verdict.accepted) throw std::runtime_error(std::string("lift refused: ") + (verdict.reason ? verdict.reason : "?"));
    }
    for (int k = 0; k < 40 && loop->state() == rt::control::RigState::lifting; ++k) run(0.05);
    run(settle_s);
    if (loop->state() != rt::control::RigState::levitating)
      throw std::runtime_error(std::string("not levitating: ") + rt::control::to_string(loop->state()) +
                               " y_D = " + std::to_string(loop->last_sample().position_m[1]) +
                               " y_ND = " + std::to_string(loop->last_sample().position_m[3]) +
                               " x_D = " + std::to_string(loop->last_sample().position_m[0]));
  }
};

}  // namespace test_support
