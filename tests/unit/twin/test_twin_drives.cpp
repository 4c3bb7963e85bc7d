// CiA 402 state machine and drive behaviour of the twin.
#include <gtest/gtest.h>

#include <cmath>

#include "rt/twin/cia402_state_machine.hpp"
#include "rt/twin/digital_twin.hpp"
#include "tests/unit/twin/twin_test_support.hpp"

using rt::bus::DriveIndex;
using rt::twin::Cia402State;
using rt::twin::Cia402StateMachine;
namespace cw = rt::bus::controlword;
namespace sw = rt::bus::statusword;

TEST(Cia402, PowerUpSequenceReachesOperationEnabledOneTransitionPerCycle) {
  Cia402StateMachine sm;
  EXPECT_EQ(sm.statusword() & sw::mask_short, sw::switch_on_disabled);
  sm.on_controlword(cw::enable_operation);  // not allowed from switch_on_disabled
  EXPECT_EQ(sm.state(), Cia402State::switch_on_disabled);
  sm.on_controlword(cw::shutdown);
  EXPECT_EQ(sm.statusword() & sw::mask_long, sw::ready_to_switch_on);
  sm.on_controlword(cw::enable_operation);  // implies switch on first
  EXPECT_EQ(sm.statusword() & sw::mask_long, sw::switched_on);
  sm.on_controlword(cw::enable_operation);
  EXPECT_EQ(sm.statusword() & sw::mask_long, sw::operation_enabled);
  EXPECT_TRUE(sm.inverter_enabled());
  sm.on_controlword(cw::switch_on);  // disable operation
  EXPECT_EQ(sm.state(), Cia402State::switched_on);
  sm.on_controlword(cw::shutdown);
  EXPECT_EQ(sm.state(), Cia402State::ready_to_switch_on);
  sm.on_controlword(cw::disable_voltage);
  EXPECT_EQ(sm.state(), Cia402State::switch_on_disabled);
}

TEST(Cia402, QuickStopAndFaultResetOnRisingEdgeOnly) {
  Cia402StateMachine sm;
  for (auto c : {cw::shutdown, cw::switch_on, cw::enable_operation}) sm.on_controlword(c);
  sm.on_controlword(cw::quick_stop);
  EXPECT_EQ(sm.statusword() & sw::mask_long, sw::quick_stop_active);
  sm.quick_stop_complete();
  EXPECT_EQ(sm.state(), Cia402State::switch_on_disabled);

  sm.raise_fault(0x2310);
  EXPECT_EQ(sm.statusword() & sw::mask_short, sw::fault);
  EXPECT_EQ(sm.error_code(), 0x2310);
  sm.on_controlword(cw::enable_operation);  // ignored in fault
  EXPECT_EQ(sm.state(), Cia402State::fault);
  sm.on_controlword(cw::fault_reset);       // rising edge
  EXPECT_EQ(sm.state(), Cia402State::switch_on_disabled);
  EXPECT_EQ(sm.error_code(), 0);
  sm.raise_fault(0x5530);
  sm.on_controlword(cw::fault_reset);  // bit 7 still high: no new edge
  EXPECT_EQ(sm.state(), Cia402State::fault);
  sm.on_controlword(0);
  sm.on_controlword(cw::fault_reset);
  EXPECT_EQ(sm.state(), Cia402State::switch_on_disabled);
}

TEST(TwinDrives, NoCurrentUnlessOperationEnabled) {
  auto p = twin_test::quiet_parameters();
  rt::twin::DigitalTwin twin(p);
  twin.set_rotor_clamped(true);
  rt::bus::ProcessOutputs out{};
  out.drives[1].current_ref_a_ma = 3000;
  for (int k = 0; k < 50; ++k) {
    out.drives[1].controlword = k == 0 ? cw::shutdown : cw::switch_on;  // switched on, never enabled
    twin.apply_outputs(out);
    twin.step();
  }
  EXPECT_EQ(twin.inputs().drives[1].current_a_ma, 0);
  EXPECT_EQ(twin.drive_state(DriveIndex::levitation_d), Cia402State::switched_on);
}

TEST(TwinDrives, OvercurrentTripsTheDriveWithErrorCode) {
  auto p = twin_test::quiet_parameters();
  p.levitation_drive.overcurrent_trip_a = 3.0;  // below the reference: the drive must trip
  rt::twin::DigitalTwin twin(p);
  twin.set_rotor_clamped(true);
  rt::bus::ProcessOutputs out{};
  out.drives[1].current_ref_a_ma = 5000;
  twin_test::enable_drives(twin, {DriveIndex::levitation_d}, out);
  for (int k = 0; k < 40; ++k) twin.step();
  const auto& in = twin.inputs().drives[1];
  EXPECT_EQ(in.statusword & sw::mask_short, sw::fault);
  EXPECT_EQ(in.error_code, rt::twin::DriveModel::kErrorOvercurrent);
  for (int k = 0; k < 4; ++k) twin.step();
  EXPECT_EQ(twin.inputs().drives[1].current_a_ma, 0);  // inverter off: current collapsed
}

TEST(TwinDrives, ReferenceIsLimitedToTheDriveCurrentLimit) {
  auto p = twin_test::quiet_parameters();
  p.levitation_drive.current_limit_a = 4.0;
  rt::twin::DigitalTwin twin(p);
  twin.set_rotor_clamped(true);
  rt::bus::ProcessOutputs out{};
  out.drives[1].current_ref_a_ma = 6000;
  out.drives[1].current_ref_b_ma = 8000;  // |i_ref| = 10 A → scaled to 4 A along the same direction
  twin_test::enable_drives(twin, {DriveIndex::levitation_d}, out);
  for (int k = 0; k < 200; ++k) twin.step();
  const auto s = twin.true_state();
  EXPECT_NEAR(s.current_a_a[1], 2.4, 0.01);
  EXPECT_NEAR(s.current_b_a[1], 3.2, 0.01);
}

TEST(TwinDrives, AxialDriveMovesTheAxialPointMass) {
  auto p = twin_test::quiet_parameters();
  rt::twin::DigitalTwin twin(p);
  rt::bus::ProcessOutputs out{};
  out.drives[0].current_ref_a_ma = 1000;
  out.drives[0].current_ref_b_ma = 1000;  // ignored by the single-axis drive
  twin_test::enable_drives(twin, {DriveIndex::axial}, out);
  for (int k = 0; k < 20; ++k) twin.step();
  const auto s = twin.true_state();
  EXPECT_EQ(s.current_b_a[0], 0.0);
  EXPECT_GT(s.axial_position_m, 0.0);  // pushed towards +z by K_i,ax·i
  EXPECT_EQ(twin.inputs().drives[0].current_b_ma, 0);
}

TEST(TwinDrives, CurrentRunawayRisesAtTheVoltageLimitThroughTheOvercurrentWindowUntilTheDriveTrips) {
  auto p = twin_test::quiet_parameters();
  rt::twin::DigitalTwin twin(p);
  twin.set_rotor_clamped(true);
  rt::bus::ProcessOutputs out{};
  out.drives[1].current_ref_a_ma = 2000;
  twin_test::enable_drives(twin, {DriveIndex::levitation_d}, out);
  for (int k = 0; k < 40; ++k) twin.step();
  ASSERT_NEAR(twin.inputs().drives[1].current_a_ma, 2000, 20);
  twin.inject_overcurrent(DriveIndex::levitation_d);
  double expected = twin.inputs().drives[1].current_a_ma * 1e-3;
  int cycles_seen_above_12a = 0;
  for (int k = 0; k < 10 && (twin.inputs().drives[1].statusword & sw::mask_short) != sw::fault; ++k) {
    twin.step();
    const double i = twin.inputs().drives[1].current_a_ma * 1e-3;
    if ((twin.inputs().drives[1].statusword & sw::mask_short) != sw::fault) {
      EXPECT_GT(i, expected) << "cycle " << k;  // rises every cycle
      if (i > 12.0) ++cycles_seen_above_12a;
    }
    expected = i;
  }
  EXPECT_EQ(twin.inputs().drives[1].statusword & sw::mask_short, sw::fault);
  EXPECT_EQ(twin.inputs().drives[1].error_code, rt::twin::DriveModel::kErrorOvercurrent);
  // Rising ≈ 4.5 A per cycle, the current is seen above a 12 A supervisor threshold for at least one
  // cycle before the drive's own 20 A protection trips.
  EXPECT_GE(cycles_seen_above_12a, 1);
  for (int k = 0; k < 4; ++k) twin.step();
  EXPECT_EQ(twin.inputs().drives[1].current_a_ma, 0);
}

TEST(TwinDrives, CurrentRunawayEndsWhenTheInverterIsSwitchedOff) {
  auto p = twin_test::quiet_parameters();
  rt::twin::DigitalTwin twin(p);
  twin.set_rotor_clamped(true);
  rt::bus::ProcessOutputs out{};
  twin_test::enable_drives(twin, {DriveIndex::torque_d}, out);
  twin.inject_overcurrent(DriveIndex::torque_d);
  twin.step();
  EXPECT_GT(std::abs(twin.inputs().drives[3].current_a_ma), 5000);
  out.drives[3].controlword = rt::bus::controlword::shutdown;
  twin.apply_outputs(out);
  for (int k = 0; k < 10; ++k) twin.step();
  EXPECT_EQ(twin.inputs().drives[3].current_a_ma, 0);
  EXPECT_NE(twin.inputs().drives[3].statusword & sw::mask_short, sw::fault);
  // enabled again, the drive regulates normally: the runaway was a one-off
  out.drives[3].controlword = rt::bus::controlword::switch_on;
  twin.apply_outputs(out);
  twin.step();
  out.drives[3].controlword = rt::bus::controlword::enable_operation;
  out.drives[3].current_ref_b_ma = 1000;
  twin.apply_outputs(out);
  for (int k = 0; k < 40; ++k) twin.step();
  EXPECT_NEAR(twin.inputs().drives[3].current_b_ma, 1000, 30);
  EXPECT_NEAR(twin.inputs().drives[3].current_a_ma, 0, 30);
}
