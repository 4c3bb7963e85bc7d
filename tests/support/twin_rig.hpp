#pragma once
/// Test fixture: the digital twin behind a SimBus and the loop lifted to levitation in virtual time
/// with the default rigid design of steps II–III (LQR, Kalman observer, axial PID on
/// config/machine.json), as a user must lift before anything is identified. The identification
/// code under test only sees the loop; the tests read the twin's truth to judge it.
///
/// Truths: config/rig-sim.json (drives, sensors, contact, noise) with the rotor's rigid-body data set
/// to the model's — mass, inertias and geometry are what the fit holds fixed (force-to-displacement
/// FRFs determine only K/m; docs/ident.md) — and the parameters the identification estimates set
/// where the test wants them, away from the prior it starts from (rt/ident/flexible_model.hpp:
/// K_x 672 N/mm, K_i 29 N/A, mode 600 Hz, ζ 0.007, shapes −0.11 / 0.42).

#include <memory>
#include <stdexcept>
#include <string>

#include "config/loader/machine_config.hpp"
#include "config/loader/rig_sim_config.hpp"
#include "rt/bus/sim/sim_bus.hpp"
#include "rt/control/gain_set.hpp"
#include "rt/design/axial_pid.hpp"
#include "rt/design/gain_set_conversion.hpp"
#include "rt/design/radial_design.hpp"
#include "rt/loop/cycle_clock.hpp"
#include "rt/loop/rig_loop.hpp"
#include "rt/model/machine_parameters.hpp"

namespace test_support {

/// What the operator believes: config/machine.json (Table 1). Tests run in the source directory.
inline rt::model::MachineParameters model_machine() { return cfg::load_machine_parameters("config"); }

/// config/rig-sim.json with the rotor's rigid-body data of `model`.
inline rt::twin::RigSimParameters rig_sim_with_model_rotor(const rt::model::MachineParameters& model) {
  rt::twin::RigSimParameters p = cfg::load_rig_sim_config("config/rig-sim.json");
  p.rotor.mass_kg = model.mass_kg;
  p.rotor.transverse_inertia_kgm2 = model.transverse_inertia_kgm2;
  p.rotor.polar_inertia_kgm2 = model.polar_inertia_kgm2;
  p.rotor.bearing_d_z_m = -model.a_m;
  p.rotor.bearing_nd_z_m = model.b_m;
  p.rotor.sensor_d_z_m = -model.c_m;
  p.rotor.sensor_nd_z_m = model.d_m;
  return p;
}

/// Every identified parameter offset from the prior: mode 650 Hz (+8.3 %), ζ 0.0085 (+21 %), mode
/// shapes ±20 % per end, K_x +6 % (D) / −6 % (ND), K_i −6 % (D) / +6 % (ND), the drives' winding
/// R and L 5 % above the values their current loops were tuned on.
inline rt::twin::RigSimParameters offset_truth(const rt::model::MachineParameters& model) {
  rt::twin::RigSimParameters p = rig_sim_with_model_rotor(model);
  p.bending.frequency_hz = 650.0;
  p.bending.damping_ratio = 0.0085;
  p.bending.shape_bearing_d = -0.11 * 1.2;
  p.bending.shape_bearing_nd = -0.11 * 0.8;
  p.bending.shape_sensor_d = 0.42 * 0.8;
  p.bending.shape_sensor_nd = 0.42 * 1.2;
  p.bearing_d.position_stiffness_n_per_m = 672e3 * 1.06;
  p.bearing_nd.position_stiffness_n_per_m = 672e3 * 0.94;
  p.bearing_d.current_stiffness_n_per_a = 29.0 * 0.94;
  p.bearing_nd.current_stiffness_n_per_a = 29.0 * 1.06;
  auto& drive = p.levitation_drive;
  drive.winding_resistance_ohm = drive.tuning_resistance_ohm * 1.05;
  drive.winding_inductance_h = drive.tuning_inductance_h * 1.05;
  return p;
}

/// `p` with K_x and K_i of both bearings × `k` and the bending mode's frequency × `mode`.
inline rt::twin::RigSimParameters scaled_truth(rt::twin::RigSimParameters p, double k, double mode) {
  p.bearing_d.position_stiffness_n_per_m *= k;
  p.bearing_nd.position_stiffness_n_per_m *= k;
  p.bearing_d.current_stiffness_n_per_a *= k;
  p.bearing_nd.current_stiffness_n_per_a *= k;
  p.bending.frequency_hz *= mode;
  return p;
}

/// The default rigid design a user lifts with (POST /api/designs {"method": "lqr"}).
inline rt::control::RadialGainSet default_rigid_design(const rt::model::MachineParameters& model) {
  return rt::design::to_radial_gain_set(
      rt::design::design_radial(model, rt::design::default_request(model, rt::design::DesignMethod::lqr)));
}

struct TwinRig {
  rt::model::MachineParameters machine;   // what the operator believes (config/machine.json)
  std::unique_ptr<rt::bus::sim::SimBus> bus;
  std::unique_ptr<rt::loop::RigLoop> loop;
  rt::loop::VirtualClock clock{50e-6};
  rt::control::RadialGainSet radial{};
  rt::control::AxialPidGains axial{};

  explicit TwinRig(const rt::twin::RigSimParameters& truth, const rt::model::MachineParameters& model = model_machine())
      : machine(model) {
    bus = std::make_unique<rt::bus::sim::SimBus>(truth);
    rt::loop::LoopConfig cfg;
    cfg.supervisor.clearance_m = machine.backup_clearance_m;
    cfg.supervisor.axial_clearance_m = machine.axial.clearance_m;
    cfg.telemetry_capacity = 256;
    loop = std::make_unique<rt::loop::RigLoop>(cfg, *bus);
    radial = default_rigid_design(machine);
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
