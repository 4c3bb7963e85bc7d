#pragma once
// Helpers shared by the twin tests.
#include <cstdint>

#include "rt/bus/process_image.hpp"
#include "rt/twin/digital_twin.hpp"

namespace twin_test {

/// Parameters with no noise, no runout and the rotor starting at the centre.
inline rt::twin::RigSimParameters quiet_parameters() {
  rt::twin::RigSimParameters p;
  p.sensors.radial_noise_m = p.sensors.axial_noise_m = 0.0;
  p.levitation_drive.current_noise_a = p.torque_drive.current_noise_a = p.axial_drive.current_noise_a = 0.0;
  p.simulation.start_on_backup_bearings = false;
  return p;
}

/// Runs the CiA 402 sequence shutdown → switch on → enable operation on the given drives
/// (one cycle each, plus one to settle) with zero references.
inline void enable_drives(rt::twin::DigitalTwin& twin, std::initializer_list<rt::bus::DriveIndex> drives,
                          rt::bus::ProcessOutputs& out) {
  for (std::uint16_t cw : {rt::bus::controlword::shutdown, rt::bus::controlword::switch_on,
                           rt::bus::controlword::enable_operation}) {
    for (auto d : drives) out.drives[static_cast<std::size_t>(d)].controlword = cw;
    twin.apply_outputs(out);
    twin.step();
  }
}

inline std::size_t idx(rt::bus::DriveIndex d) { return static_cast<std::size_t>(d); }

}  // namespace twin_test
