#pragma once
/// @file
/// Step VI of the paper (Fig. 12) from the command line: lift the rotor on the twin with the design
/// under test, run the stepped sine of rt/excite on all four radial inputs in virtual time (then a
/// dense pass around the first flexible mode), estimate the plant FRF (rt/ident, indirect closed-loop
/// method) and set it against the rigid design model.
#include <nlohmann/json.hpp>

#include "rt/model/machine_parameters.hpp"
#include "rt/twin/rig_sim_parameters.hpp"
#include "tools/commission/twin_experiments.hpp"

namespace commission {

struct IdentificationOptions {
  double f_min_hz = 1.0;     ///< the paper's band: 1–750 Hz
  double f_max_hz = 750.0;
  int points = 36;           ///< log-spaced points per input
  double hold_s = 1.0;       ///< levitating before the sweep
  bool refine_mode = true;   ///< a second pass of 31 points between the coarse mode peak's grid neighbours
};

/// JSON: status, rig time, per point the diagonal of G and of the rigid model (dB, degrees), the
/// lowest coherence and the largest σ_|G|/|G| of the diagonal, and a summary (first flexible mode,
/// its peak over the rigid model, the rigid band's largest deviation, the low-frequency uncertainty).
nlohmann::json run_identification(const rt::model::MachineParameters& machine, const rt::twin::RigSimParameters& rig,
                                  const ControllerUnderTest& controller, const IdentificationOptions& options);

}  // namespace commission
