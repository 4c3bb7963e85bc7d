#pragma once
/// @file
/// `commission --step twin-frf`: the digital twin's own linearised radial plant for a rig-sim file,
/// as the loop sees it — the truth an identification on that twin is judged against, computed from
/// the twin's parameters and never from the identification's model or its prior.
///
/// G(f) = H(e^{jωT})·e^{−jωT·L}: H from `DigitalTwin::linearised_plant_frf` (the twin's one-cycle
/// map at standstill read off its real step: current loops, delay, rigid rotor, bending mode;
/// docs/twin.md), L = the loop's bus latency in cycles (its outputs are staged one cycle per unit).

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace commission {

/// {"rig_sim", "latency_cycles", "frequency_hz": [n], "G": [n][4][4][re, im],
///  "G_magnitude_db": [n][4][4], "G_phase_deg": [n][4][4], "outputs", "inputs", "note"}; a magnitude
/// is null where G is exactly zero (the x–y cross terms at standstill).
/// Throws cfg::RigSimConfigError naming the key for a bad file.
nlohmann::json twin_frf_json(const std::string& rig_sim_file, const std::vector<double>& frequencies_hz, int latency_cycles);

}  // namespace commission
