#pragma once
/// @file
/// Steps IV–V and the rotation test of the paper run in virtual time on the realtime loop, for the
/// command line: the lift-up on the design model (step IV, `rt::bus::DesignModelBus`) or on the
/// digital twin (step V, `rt::bus::sim::SimBus`), and rotation at given speeds on the twin. Same loop,
/// same gain sets and the same seeded twin as the server, so a run is bit-identical every time.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rt/control/gain_set.hpp"
#include "rt/loop/liftup.hpp"
#include "rt/model/machine_parameters.hpp"
#include "rt/twin/rig_sim_parameters.hpp"

namespace commission {

struct ControllerUnderTest {
  rt::control::RadialGainSet radial;
  rt::control::AxialPidGains axial;
};

enum class LiftupPlant { design_model, twin };

/// A lift-up from the backup bearings (step profile unless `options` says otherwise) with the
/// project's documented requirements; the drive limit comes from `machine`.
rt::loop::LiftupResult run_liftup_on(LiftupPlant plant, const rt::model::MachineParameters& machine,
                                     const rt::twin::RigSimParameters& rig, const ControllerUnderTest& controller,
                                     const rt::loop::LiftupOptions& options);

/// Metrics, requirements verdict and failures as JSON (units in the keys).
nlohmann::json liftup_json(const rt::loop::LiftupResult& result);

/// Writes the traces (time, positions, measured and reference dq currents per end) as CSV.
/// Throws std::runtime_error naming the path when it cannot be written.
void write_liftup_csv(const std::string& path, const rt::loop::LiftupTraces& traces);

struct RotationOptions {
  std::vector<double> speeds_rpm{150.0, 300.0};
  int revolutions = 10;          ///< whole turns recorded per speed
  double hold_s = 2.0;           ///< levitating before the first speed (the integrators settle)
  double settle_s = 1.0;         ///< speed within settle_fraction of the command this long before recording
  double settle_fraction = 0.03; ///< as the server's rotation runs
  double timeout_s = 30.0;       ///< loop time allowed to settle at a speed
  std::string trace_path;        ///< CSV of every recorded sample (all speeds) if not empty
};

/// Lifts the rotor on the twin, holds, then rotates at each speed in turn and records whole turns.
/// JSON: the lift-up, then per speed the 1× position and current per end, the orbit 0-peak, the
/// position fluctuation and the currents (tools/commission/rotation_metrics.hpp).
nlohmann::json run_rotation(const rt::model::MachineParameters& machine, const rt::twin::RigSimParameters& rig,
                            const ControllerUnderTest& controller, const RotationOptions& options);

}  // namespace commission
