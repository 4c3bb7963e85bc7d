#include <gtest/gtest.h>

#include "rt/bus/ethercat/cia402.hpp"
#include "rt/bus/process_image.hpp"

using namespace rt::bus::ethercat::cia402;
namespace cw = rt::bus::controlword;

TEST(Cia402, StatuswordDecodingUsesTheStandardMasks) {
  EXPECT_EQ(decode(0x0040), State::switch_on_disabled);
  EXPECT_EQ(decode(0x0250), State::switch_on_disabled);  // extra bits (remote, voltage) ignored
  EXPECT_EQ(decode(0x0021), State::ready_to_switch_on);
  EXPECT_EQ(decode(0x0233), State::switched_on);
  EXPECT_EQ(decode(0x1637), State::operation_enabled);
  EXPECT_EQ(decode(0x0007), State::quick_stop_active);
  EXPECT_EQ(decode(0x0008), State::fault);
  EXPECT_EQ(decode(0x0218), State::fault);
  for (State s : {State::switch_on_disabled, State::ready_to_switch_on, State::switched_on, State::operation_enabled,
                  State::quick_stop_active, State::fault}) {
    EXPECT_EQ(decode(statusword_for(s)), s);
  }
}

TEST(Cia402, DeviceFollowsTheStandardSequence) {
  Drive d;
  EXPECT_EQ(d.state(), State::switch_on_disabled);
  d.apply(cw::enable_operation);  // cannot jump
  EXPECT_EQ(d.state(), State::switch_on_disabled);
  d.apply(cw::shutdown);
  EXPECT_EQ(d.state(), State::ready_to_switch_on);
  d.apply(cw::switch_on);
  EXPECT_EQ(d.state(), State::switched_on);
  d.apply(cw::enable_operation);
  EXPECT_TRUE(d.power_enabled());
  d.apply(cw::quick_stop);
  EXPECT_EQ(d.state(), State::quick_stop_active);
  d.apply(cw::enable_operation);
  EXPECT_EQ(d.state(), State::operation_enabled);
  d.apply(cw::disable_voltage);
  EXPECT_EQ(d.state(), State::switch_on_disabled);
}

TEST(Cia402, FaultNeedsARisingResetEdge) {
  Drive d;
  d.inject_fault(0x2310);
  EXPECT_EQ(d.state(), State::fault);
  EXPECT_EQ(d.error_code(), 0x2310);
  d.apply(cw::enable_operation);
  EXPECT_EQ(d.state(), State::fault);
  d.inject_fault(0x2310);
  Drive e;
  e.apply(cw::fault_reset);  // bit 7 already high before the fault: no edge afterwards
  e.inject_fault(0x3210);
  e.apply(cw::fault_reset);
  EXPECT_EQ(e.state(), State::fault);
  e.apply(0);
  e.apply(cw::fault_reset);
  EXPECT_EQ(e.state(), State::switch_on_disabled);
  EXPECT_EQ(e.error_code(), 0);
}

TEST(Cia402, MasterHelperReachesOperationEnabledFromFault) {
  Drive d;
  d.inject_fault(0x1000);
  std::uint16_t control = 0;
  for (int i = 0; i < 10 && !d.power_enabled(); ++i) {
    control = controlword_toward_enabled(d.statusword(), control);
    d.apply(control);
  }
  EXPECT_TRUE(d.power_enabled());
}
