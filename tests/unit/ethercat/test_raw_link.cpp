// Opening the raw link and the server-facing EthercatRig: errors name the interface or the field
// (without privileges the socket itself is refused, which must be reported the same way).
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "rt/bus/ethercat/ethercat_rig.hpp"
#include "rt/bus/ethercat/raw_socket_link.hpp"
#include "tests/support/ethercat_machine_config.hpp"

using namespace rt::bus::ethercat;

TEST(RawSocketLink, UnknownInterfaceIsAClearError) {
  try {
    RawSocketLink link("nosuchif0");
    FAIL() << "opened a link on a missing interface";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("interface \"nosuchif0\""), std::string::npos) << e.what();
  }
  EXPECT_THROW(RawSocketLink(""), std::runtime_error);
  EXPECT_THROW(RawSocketLink(std::string(40, 'x')), std::runtime_error);
}

TEST(EthercatRig, InvalidConfigIsRefusedBeforeTouchingTheNetwork) {
  auto config = ecat_test::machine_config();
  config.slaves[0].input_bytes = 24;
  try {
    EthercatRig::open("nosuchif0", config);
    FAIL() << "accepted an invalid config";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "ethercat config: slaves[0] (sensor_terminal).input_bytes: 24 does not match the process image (26)");
  }
}
