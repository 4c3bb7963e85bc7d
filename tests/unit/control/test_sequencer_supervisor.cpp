#include <gtest/gtest.h>

#include <string>

#include "rt/control/sequencer.hpp"
#include "rt/control/supervisor.hpp"

using namespace rt::control;

namespace {
const RadialVector kResting = (RadialVector() << 0.0, -300e-6, 0.0, -300e-6).finished();
constexpr double kDt = 50e-6;

void run_until_levitating(Sequencer& s) {
  for (int k = 0; k < 1000 && s.state() == RigState::lifting; ++k) s.update(kDt, RadialVector::Zero(), 0.0, false);
}
}  // namespace

TEST(Sequencer, FullCycleLandedLiftLevitateRotateIdentifyLand) {
  Sequencer s;
  EXPECT_EQ(s.state(), RigState::landed);
  ASSERT_EQ(s.request_lift(LiftProfile::step, 0.0, kResting), nullptr);
  EXPECT_EQ(s.state(), RigState::lifting);
  EXPECT_TRUE(s.reference().isZero());  // step reference
  run_until_levitating(s);
  EXPECT_EQ(s.state(), RigState::levitating);
  ASSERT_EQ(s.request_identify_begin(), nullptr);
  EXPECT_EQ(s.state(), RigState::identifying);
  ASSERT_EQ(s.request_identify_end(), nullptr);
  ASSERT_EQ(s.request_rotate(31.4), nullptr);
  EXPECT_EQ(s.state(), RigState::rotating);
  EXPECT_DOUBLE_EQ(s.speed_reference(), 31.4);
  ASSERT_EQ(s.request_rotate(62.8), nullptr);  // speed change while rotating
  ASSERT_EQ(s.request_stop_rotation(), nullptr);
  s.update(kDt, RadialVector::Zero(), 10.0, false);
  EXPECT_EQ(s.state(), RigState::rotating);  // still spinning
  s.update(kDt, RadialVector::Zero(), 0.5, false);
  EXPECT_EQ(s.state(), RigState::levitating);
  ASSERT_EQ(s.request_land(), nullptr);
  for (int k = 0; k < 10000 && s.state() == RigState::landing; ++k) s.update(kDt, RadialVector::Zero(), 0.0, false);
  EXPECT_EQ(s.state(), RigState::landed);
  EXPECT_TRUE(s.reference().isApprox(kResting));
}

TEST(Sequencer, RampReferenceMovesLinearlyFromRestToCentre) {
  Sequencer s;
  ASSERT_EQ(s.request_lift(LiftProfile::ramp, 0.1, kResting), nullptr);
  EXPECT_TRUE(s.reference().isApprox(kResting));
  for (int k = 0; k < 1000; ++k) s.update(kDt, kResting, 0.0, true);  // 50 ms
  EXPECT_NEAR(s.reference()(1), -150e-6, 1e-9);
  EXPECT_EQ(s.state(), RigState::lifting);
}

TEST(Sequencer, EveryTransitionThatShouldBeRefusedIsRefused) {
  struct Case {
    const char* name;
    RigState from;
  };
  auto reach = [](RigState target) {
    Sequencer s;
    if (target == RigState::landed) return s;
    if (target == RigState::tripped) {
      s.trip();
      return s;
    }
    s.request_lift(LiftProfile::step, 0.0, kResting);
    if (target == RigState::lifting) return s;
    if (target == RigState::landing) {
      s.request_land();
      return s;
    }
    run_until_levitating(s);
    if (target == RigState::identifying) s.request_identify_begin();
    if (target == RigState::rotating) s.request_rotate(31.4);
    return s;
  };
  // allowed[state][request] for requests lift, land, rotate, stop, identify_begin, identify_end, reset
  const RigState states[] = {RigState::landed, RigState::lifting, RigState::levitating, RigState::identifying,
                             RigState::rotating, RigState::landing, RigState::tripped};
  const bool allowed[7][7] = {
      //  lift   land   rotate stop   id_b   id_e   reset
      {true, false, false, false, false, false, false},   // landed
      {false, true, false, false, false, false, false},   // lifting
      {false, true, true, false, true, false, false},     // levitating
      {false, false, false, false, false, true, false},   // identifying
      {false, false, true, true, false, false, false},    // rotating
      {false, false, false, false, false, false, false},  // landing
      {false, false, false, false, false, false, true},   // tripped
  };
  for (int si = 0; si < 7; ++si) {
    for (int ri = 0; ri < 7; ++ri) {
      Sequencer s = reach(states[si]);
      ASSERT_EQ(s.state(), states[si]);
      const char* why = nullptr;
      switch (ri) {
        case 0: why = s.request_lift(LiftProfile::step, 0.0, kResting); break;
        case 1: why = s.request_land(); break;
        case 2: why = s.request_rotate(31.4); break;
        case 3: why = s.request_stop_rotation(); break;
        case 4: why = s.request_identify_begin(); break;
        case 5: why = s.request_identify_end(); break;
        case 6: why = s.request_reset(); break;
      }
      EXPECT_EQ(why == nullptr, allowed[si][ri]) << to_string(states[si]) << " request " << ri
                                                 << (why ? std::string(" refused: ") + why : " accepted");
      if (why != nullptr) {
        EXPECT_EQ(s.state(), states[si]) << "a refused request changed the state";
      }
    }
    Sequencer s = reach(states[si]);
    s.trip();
    EXPECT_EQ(s.state(), RigState::tripped) << "trip from " << to_string(states[si]);
  }
  Sequencer s;
  EXPECT_NE(s.request_lift(LiftProfile::ramp, -1.0, kResting), nullptr);
  EXPECT_EQ(s.state(), RigState::landed);
  s.request_lift(LiftProfile::step, 0.0, kResting);
  run_until_levitating(s);
  EXPECT_NE(s.request_rotate(-5.0), nullptr);
  EXPECT_NE(s.request_rotate(1e6), nullptr);
  EXPECT_EQ(s.state(), RigState::levitating);
}

TEST(Sequencer, LiftTimeoutReported) {
  SequencerConfig c;
  c.lift_timeout_s = 0.01;
  Sequencer s(c);
  s.request_lift(LiftProfile::step, 0.0, kResting);
  bool timeout = false;
  for (int k = 0; k < 400 && !timeout; ++k) timeout = s.update(kDt, kResting, 0.0, true);
  EXPECT_TRUE(timeout);
}

namespace {
SupervisorInputs healthy(RigState state) {
  SupervisorInputs in;
  in.state = state;
  in.drive_enabled = {true, true, true, false, false};
  for (auto& s : in.statusword) s = rt::bus::statusword::operation_enabled;
  in.current_magnitude_a = {0.1, 2.0, 2.0, 0.0, 0.0};
  return in;
}
}  // namespace

TEST(Supervisor, EachCauseTripsWithItsName) {
  SupervisorConfig cfg;
  cfg.clearance_m = 300e-6;
  cfg.position_trip_fraction = 0.5;
  {
    Supervisor s(cfg);
    EXPECT_EQ(s.check(healthy(RigState::levitating)), TripCause::none);
  }
  {
    Supervisor s(cfg);
    auto in = healthy(RigState::levitating);
    in.position_m[3] = -151e-6;
    EXPECT_EQ(s.check(in), TripCause::position_limit);
    in.state = RigState::lifting;  // not yet levitated: the rotor starts on the backup bearing
    EXPECT_EQ(s.check(in), TripCause::none);
    in.state = RigState::levitating;
    in.position_m[3] = 0.0;
    in.position_m[0] = 110e-6;  // each axis below 150 µm, the radius 155.6 µm above
    in.position_m[1] = 110e-6;
    EXPECT_EQ(s.check(in), TripCause::position_limit);
    in.position_m[0] = in.position_m[1] = 0.0;
    in.axial_position_m = 200e-6;
    EXPECT_EQ(s.check(in), TripCause::position_limit);
  }
  {
    Supervisor s(cfg);
    auto in = healthy(RigState::levitating);
    in.current_magnitude_a[2] = 12.5;
    EXPECT_EQ(s.check(in), TripCause::overcurrent);
  }
  {
    Supervisor s(cfg);
    auto in = healthy(RigState::levitating);
    in.all_finite = false;
    EXPECT_EQ(s.check(in), TripCause::non_finite);
  }
  {
    Supervisor s(cfg);
    auto in = healthy(RigState::levitating);
    in.bus_status = rt::bus::BusStatus::frame_lost;
    for (int k = 1; k < cfg.bus_errors_to_trip; ++k) ASSERT_EQ(s.check(in), TripCause::none) << k;
    EXPECT_EQ(s.check(in), TripCause::bus_fault);  // the bus_errors_to_trip-th consecutive
  }
  {
    Supervisor s(cfg);
    auto in = healthy(RigState::landed);  // no current flows: bus errors are counted, not tripped on
    in.bus_status = rt::bus::BusStatus::link_down;
    for (int k = 0; k < 2 * cfg.bus_errors_to_trip; ++k) EXPECT_EQ(s.check(in), TripCause::none);
    in.state = RigState::lifting;  // a lift-up on a still-broken bus trips at once
    EXPECT_EQ(s.check(in), TripCause::bus_fault);
  }
  {
    Supervisor s(cfg);
    auto in = healthy(RigState::levitating);
    in.statusword[1] = 0x0008;
    EXPECT_EQ(s.check(in), TripCause::drive_fault);
    in = healthy(RigState::levitating);
    in.error_code[0] = 0x2310;
    EXPECT_EQ(s.check(in), TripCause::drive_fault);
    in = healthy(RigState::levitating);
    in.error_code[4] = 0x2310;  // a drive not enabled is ignored
    EXPECT_EQ(s.check(in), TripCause::none);
  }
  {
    Supervisor s(cfg);
    auto in = healthy(RigState::levitating);
    in.sensor_status = 1u << 2;
    EXPECT_EQ(s.check(in), TripCause::sensor_fault);
  }
  {
    Supervisor s(cfg);
    auto in = healthy(RigState::levitating);
    in.speed_rad_s = 4000.0;
    EXPECT_EQ(s.check(in), TripCause::speed_limit);
  }
}

TEST(Supervisor, RepeatedOverrunsTripIsolatedOnesDoNot) {
  SupervisorConfig cfg;
  cfg.max_overruns = 3;
  cfg.overrun_window_cycles = 100;
  Supervisor s(cfg);
  auto in = healthy(RigState::levitating);
  // one overrun every 50 cycles: 2 per window, below the limit of 3
  for (int k = 0; k < 2000; ++k) {
    in.overrun = (k % 50) == 0;
    ASSERT_EQ(s.check(in), TripCause::none) << k;
  }
  // four in quick succession
  TripCause c = TripCause::none;
  for (int k = 0; k < 4 && c == TripCause::none; ++k) {
    in.overrun = true;
    c = s.check(in);
  }
  EXPECT_EQ(c, TripCause::overruns);
}

TEST(Supervisor, OverrunsWhileLandedNeverTrip) {
  SupervisorConfig cfg;
  cfg.max_overruns = 3;
  cfg.overrun_window_cycles = 100;
  Supervisor s(cfg);
  auto in = healthy(RigState::landed);
  in.overrun = true;
  in.missed_deadlines = 1000;
  for (int k = 0; k < 500; ++k) ASSERT_EQ(s.check(in), TripCause::none) << k;
  // the same stall with currents flowing trips at once
  in.state = RigState::lifting;
  EXPECT_EQ(s.check(in), TripCause::overruns);
}

TEST(Supervisor, OneLongStallTripsWhileLevitated) {
  SupervisorConfig cfg;
  Supervisor s(cfg);
  auto in = healthy(RigState::levitating);
  in.overrun = true;
  in.missed_deadlines = static_cast<std::uint32_t>(cfg.max_missed_deadlines_in_a_row - 1);
  EXPECT_EQ(s.check(in), TripCause::none);
  in.missed_deadlines = static_cast<std::uint32_t>(cfg.max_missed_deadlines_in_a_row);
  EXPECT_EQ(s.check(in), TripCause::overruns);
}

// The defaults docs/realtime.md and docs/faults.md state, and their reasons there
// (tests/integration/loop/test_tolerance_margins.cpp measures the margins on the twin).
TEST(Supervisor, DefaultConfigIsTheDocumentedOne) {
  const SupervisorConfig d{};
  EXPECT_EQ(d.max_overruns, 2000);
  EXPECT_EQ(d.overrun_window_cycles, 20000);
  EXPECT_EQ(d.max_missed_deadlines_in_a_row, 100);
  EXPECT_EQ(d.bus_errors_to_trip, 40);
  EXPECT_EQ(d.drive_dropout_cycles_to_trip, 20);
  EXPECT_EQ(d.overcurrent_a, 12.0);
  EXPECT_EQ(d.position_trip_fraction, 0.8);
  EXPECT_EQ(d.max_speed_rad_s, 3300.0);
}

TEST(Supervisor, OverrunsCannotTripWhereThePlantWaitsForTheLoop) {
  SupervisorConfig cfg;
  cfg.max_overruns = 3;
  cfg.overrun_window_cycles = 100;
  Supervisor s(cfg);
  auto in = healthy(RigState::levitating);
  in.overruns_can_trip = false;
  in.overrun = true;
  in.missed_deadlines = 3000;  // a 150 ms stall
  for (int k = 0; k < 500; ++k) ASSERT_EQ(s.check(in), TripCause::none) << k;
  in.overruns_can_trip = true;
  EXPECT_EQ(s.check(in), TripCause::overruns);
}

TEST(Supervisor, OnlyTheDrivesThatCarryTheRotorTripAndTheTripNamesTheDrive) {
  Supervisor s;
  auto in = healthy(RigState::rotating);
  in.error_code[3] = 0x2310;  // torque_d: the loop stops the torque instead
  in.statusword[4] = 0x0008;  // torque_nd
  in.current_magnitude_a[3] = 15.0;
  EXPECT_EQ(s.check(in), TripCause::none);
  EXPECT_EQ(s.tripping_drive(), rt::bus::kNoDrive);
  in.error_code[2] = 0x2310;
  EXPECT_EQ(s.check(in), TripCause::drive_fault);
  EXPECT_EQ(s.tripping_drive(), 2);
  in = healthy(RigState::levitating);
  in.current_magnitude_a[0] = 12.5;
  EXPECT_EQ(s.check(in), TripCause::overcurrent);
  EXPECT_EQ(s.tripping_drive(), 0);
}

TEST(Supervisor, ADriveOutOfOperationIsRiddenThroughForTheDropoutLimitThenTrips) {
  SupervisorConfig cfg;
  Supervisor s(cfg);
  auto in = healthy(RigState::levitating);
  in.controllers_running = true;
  in.drive_operational = {true, false, true, false, false};  // levitation_d dropped out (no fault)
  for (int k = 1; k < cfg.drive_dropout_cycles_to_trip; ++k) ASSERT_EQ(s.check(in), TripCause::none) << k;
  in.drive_operational[1] = true;  // back before the limit: the count starts again
  EXPECT_EQ(s.check(in), TripCause::none);
  in.drive_operational[1] = false;
  for (int k = 1; k < cfg.drive_dropout_cycles_to_trip; ++k) ASSERT_EQ(s.check(in), TripCause::none) << k;
  EXPECT_EQ(s.check(in), TripCause::drive_lost);
  EXPECT_EQ(s.tripping_drive(), 1);
}

TEST(Sequencer, CoastStopsTheSpeedReferenceAndEndsInLevitatingOnceStopped) {
  Sequencer q;
  const RadialVector rest = RadialVector::Constant(-250e-6);
  ASSERT_EQ(q.request_lift(LiftProfile::step, 0.0, rest), nullptr);
  for (int k = 0; k < 1000 && q.state() == RigState::lifting; ++k) q.update(50e-6, RadialVector::Zero(), 0.0, false);
  ASSERT_EQ(q.state(), RigState::levitating);
  ASSERT_EQ(q.request_rotate(30.0), nullptr);
  q.coast();
  EXPECT_TRUE(q.coasting());
  EXPECT_EQ(q.speed_reference(), 0.0);
  q.update(50e-6, RadialVector::Zero(), 20.0, false);
  EXPECT_EQ(q.state(), RigState::rotating);  // still turning
  ASSERT_EQ(q.request_rotate(25.0), nullptr);  // the speed loop takes over again
  EXPECT_FALSE(q.coasting());
  q.coast();
  q.update(50e-6, RadialVector::Zero(), 0.5, false);
  EXPECT_EQ(q.state(), RigState::levitating);
  EXPECT_FALSE(q.coasting());
}
