#include "tests/support/ethercat_machine_config.hpp"

namespace ecat_test {
using namespace rt::bus::ethercat;

EthercatConfig machine_config() {
  EthercatConfig c;
  const auto drive = [](const char* name, SlaveRole role, std::uint32_t serial) {
    SlaveConfig s;
    s.name = name;
    s.role = role;
    s.vendor_id = 0x00000B1C;
    s.product_code = 0x00402001;
    s.revision = 0x00010002;
    s.serial = serial;
    s.output_bytes = 10;
    s.input_bytes = 12;
    return s;
  };
  SlaveConfig sensor;
  sensor.name = "sensor_terminal";
  sensor.role = SlaveRole::sensor;
  sensor.vendor_id = 0x00000B1C;
  sensor.product_code = 0x00501001;
  sensor.revision = 0x00010000;
  sensor.serial = 1;
  sensor.output_bytes = 0;
  sensor.input_bytes = 26;
  c.slaves = {sensor,
              drive("axial_drive", SlaveRole::axial, 2),
              drive("levitation_d_drive", SlaveRole::levitation_d, 3),
              drive("levitation_nd_drive", SlaveRole::levitation_nd, 4),
              drive("torque_d_drive", SlaveRole::torque_d, 5),
              drive("torque_nd_drive", SlaveRole::torque_nd, 6)};
  return c;
}
}  // namespace ecat_test
