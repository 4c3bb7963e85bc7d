// Determinism, allocation-free stepping, sensors and the SimBus.
#include <gtest/gtest.h>

#include <numbers>

#include <cmath>
#include <complex>
#include <cstring>

#include "rt/bus/sim/sim_bus.hpp"
#include "rt/twin/digital_twin.hpp"
#include "tests/support/allocation_counter.hpp"
#include "tests/unit/twin/twin_test_support.hpp"

using rt::bus::DriveIndex;
using rt::bus::sim::SimBus;
using rt::bus::sim::StepMode;
namespace cw = rt::bus::controlword;
namespace sw = rt::bus::statusword;

namespace {

/// A deterministic excitation: enable everything, lift-ish currents, torque current.
rt::bus::ProcessOutputs pattern(int k) {
  rt::bus::ProcessOutputs out{};
  const std::uint16_t c = k < 1 ? cw::shutdown : (k < 2 ? cw::switch_on : cw::enable_operation);
  for (auto& d : out.drives) d.controlword = c;
  out.drives[1].current_ref_b_ma = 3000 + (k % 7) * 100;
  out.drives[2].current_ref_b_ma = 2500 - (k % 5) * 100;
  out.drives[3].current_ref_b_ma = 4000;
  out.drives[0].current_ref_a_ma = (k % 11) * 10;
  return out;
}

bool same_inputs(const rt::bus::ProcessInputs& a, const rt::bus::ProcessInputs& b) {
  return std::memcmp(&a.drives, &b.drives, sizeof(a.drives)) == 0 &&
         std::memcmp(&a.sensors, &b.sensors, sizeof(a.sensors)) == 0;
}
}  // namespace

TEST(TwinRuntime, SameSeedGivesBitIdenticalRunDifferentSeedDiffers) {
  rt::twin::RigSimParameters p;  // with noise, resting on the backup bearings
  p.sensors.runout_1x_d_m = 2e-6;
  rt::twin::DigitalTwin a(p), b(p);
  p.simulation.seed = 2;
  rt::twin::DigitalTwin c(p);
  bool any_difference_c = false;
  for (int k = 0; k < 1000; ++k) {
    const auto out = pattern(k);
    for (auto* t : {&a, &b, &c}) {
      t->apply_outputs(out);
      t->step();
    }
    ASSERT_TRUE(same_inputs(a.inputs(), b.inputs())) << "cycle " << k;
    any_difference_c = any_difference_c || !same_inputs(a.inputs(), c.inputs());
  }
  const auto sa = a.true_state(), sb = b.true_state();
  EXPECT_EQ(std::memcmp(sa.q.data(), sb.q.data(), sizeof(double) * 4), 0);
  EXPECT_EQ(sa.speed_rad_s, sb.speed_rad_s);
  EXPECT_GT(sa.speed_rad_s, 0.0);  // the torque drive did spin the rotor
  EXPECT_TRUE(any_difference_c);
}

TEST(TwinRuntime, StepDoesNotAllocateFreeInContactAndWhileSpinningUp) {
  auto p = twin_test::quiet_parameters();
  p.sensors.radial_noise_m = 0.3e-6;
  SimBus bus(p);
  rt::bus::ProcessInputs in{};
  // Warm-up cycle outside the counted region is not needed: construction is the only allocation.
  test_support::AllocationCounter counter;
  long contact_cycles = 0, free_cycles = 0;
  for (int k = 0; k < 6000; ++k) {
    const auto out = pattern(k);
    (void)bus.exchange(out, in);
    if (bus.twin().forces().in_contact) ++contact_cycles; else ++free_cycles;
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GT(contact_cycles, 100);                       // the rotor fell and landed
  EXPECT_GT(free_cycles, 50);                           // it started free at the centre
  EXPECT_GT(bus.twin().matrix_refresh_count(), 2);      // the gyroscopic refresh ran inside the loop
}

TEST(TwinRuntime, SensorsShowRunoutQuantisedToTheLsbAndTheEncoderAngle) {
  auto p = twin_test::quiet_parameters();
  p.sensors.runout_1x_d_m = 2.0e-6;
  p.sensors.runout_1x_d_phase_rad = 0.5;
  p.sensors.runout_2x_nd_m = 0.7e-6;
  p.sensors.lsb_m = 15e-9;
  p.motor.viscous_friction_nm_s_per_rad = 0.0;
  rt::twin::DigitalTwin twin(p);
  twin.set_rotor_clamped(true);
  auto s = twin.true_state();
  const double omega = 2.0 * std::numbers::pi * 5.0;  // 300 r/min
  s.speed_rad_s = omega;
  twin.set_true_state(s);
  const int n = 4000;  // exactly one revolution at 5 r/s
  std::complex<double> one_x_d(0.0, 0.0), two_x_nd(0.0, 0.0);
  for (int k = 0; k < n; ++k) {
    twin.step();
    const auto& sensors = twin.inputs().sensors;
    for (int c = 0; c < 4; ++c) EXPECT_EQ(sensors.position_nm[c] % 15, 0);
    const double theta = twin.true_state().angle_rad;
    EXPECT_LE(std::abs(static_cast<double>(sensors.encoder_counts) - theta * 65536.0 / (2.0 * std::numbers::pi)), 0.5 + 1e-6);
    one_x_d += sensors.position_nm[0] * 1e-9 * std::polar(1.0, -theta);
    two_x_nd += sensors.position_nm[2] * 1e-9 * std::polar(1.0, -2.0 * theta);
  }
  one_x_d *= 2.0 / n;
  two_x_nd *= 2.0 / n;
  EXPECT_NEAR(std::abs(one_x_d), 2.0e-6, 10e-9);
  EXPECT_NEAR(std::arg(one_x_d), 0.5, 0.01);
  EXPECT_NEAR(std::abs(two_x_nd), 0.7e-6, 10e-9);
}

TEST(TwinRuntime, SensorZeroOffsetShiftsTheReadingNotTheRotor) {
  auto p = twin_test::quiet_parameters();
  p.sensors.lsb_m = 0.0;
  p.sensors.zero_offset_x_d_m = -3e-6;
  p.sensors.zero_offset_y_d_m = 6e-6;
  p.sensors.zero_offset_x_nd_m = 1e-6;
  p.sensors.zero_offset_y_nd_m = 15e-6;
  rt::twin::DigitalTwin twin(p);
  twin.set_rotor_clamped(true);  // held at the magnetic centre
  twin.step();
  const auto& nm = twin.inputs().sensors.position_nm;
  EXPECT_EQ(nm[0], -3000);
  EXPECT_EQ(nm[1], 6000);
  EXPECT_EQ(nm[2], 1000);
  EXPECT_EQ(nm[3], 15000);
  EXPECT_NEAR(twin.true_state().q.norm(), 0.0, 1e-15) << "the rotor stays at the centre";
  p.sensors.zero_offset_y_nd_m = p.backup.radial_clearance_m;
  EXPECT_THROW(rt::twin::DigitalTwin{p}, std::invalid_argument) << "an offset beyond the clearance is no sensor zero";
}

TEST(TwinRuntime, SensorNoiseHasTheConfiguredSpread) {
  auto p = twin_test::quiet_parameters();
  p.sensors.radial_noise_m = 0.5e-6;
  p.sensors.lsb_m = 0.0;
  rt::twin::DigitalTwin twin(p);
  twin.set_rotor_clamped(true);
  double sum = 0.0, sum_sq = 0.0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    twin.step();
    const double v = twin.inputs().sensors.position_nm[1] * 1e-9;
    sum += v;
    sum_sq += v * v;
  }
  const double mean = sum / n;
  const double sigma = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.02e-6);
  EXPECT_NEAR(sigma, 0.5e-6, 0.02e-6);
}

TEST(SimBus, OutputsShowInTheNextExchangeLatencyOne) {
  SimBus bus(twin_test::quiet_parameters());
  EXPECT_EQ(bus.latency_cycles(), 1);
  rt::bus::ProcessOutputs out{};
  rt::bus::ProcessInputs in{};
  for (auto& d : out.drives) d.controlword = cw::shutdown;
  ASSERT_EQ(bus.exchange(out, in), rt::bus::BusStatus::ok);
  EXPECT_EQ(in.drives[1].statusword & sw::mask_short, sw::switch_on_disabled);  // not yet
  ASSERT_EQ(bus.exchange(out, in), rt::bus::BusStatus::ok);
  EXPECT_EQ(in.drives[1].statusword & sw::mask_long, sw::ready_to_switch_on);
  EXPECT_NEAR(bus.twin().time_s(), 100e-6, 1e-12);
}

TEST(SimBus, ExtraPipelineCycleDelaysOutputsByOneMoreExchange) {
  SimBus bus(twin_test::quiet_parameters(), StepMode::on_exchange, 1);
  EXPECT_EQ(bus.latency_cycles(), 2);
  rt::bus::ProcessOutputs out{};
  rt::bus::ProcessInputs in{};
  for (auto& d : out.drives) d.controlword = cw::shutdown;
  bus.exchange(out, in);
  bus.exchange(out, in);
  EXPECT_EQ(in.drives[1].statusword & sw::mask_short, sw::switch_on_disabled);
  bus.exchange(out, in);
  EXPECT_EQ(in.drives[1].statusword & sw::mask_long, sw::ready_to_switch_on);
  EXPECT_THROW(SimBus(twin_test::quiet_parameters(), StepMode::on_exchange, 9), std::invalid_argument);
}

TEST(SimBus, DroppedFramesKeepInputsAndTimeStillPasses) {
  SimBus bus(twin_test::quiet_parameters());
  rt::bus::ProcessOutputs out{};
  rt::bus::ProcessInputs in{};
  bus.exchange(out, in);
  rt::bus::ProcessInputs sentinel{};
  sentinel.sensors.position_nm[0] = 123456789;
  bus.drop_frames(2);
  EXPECT_EQ(bus.exchange(out, sentinel), rt::bus::BusStatus::frame_lost);
  EXPECT_EQ(bus.exchange(out, sentinel), rt::bus::BusStatus::frame_lost);
  EXPECT_EQ(sentinel.sensors.position_nm[0], 123456789);
  EXPECT_EQ(bus.frames_lost(), 2u);
  EXPECT_EQ(bus.twin().cycle_count(), 3u);
  EXPECT_EQ(bus.exchange(out, sentinel), rt::bus::BusStatus::ok);
  EXPECT_NE(sentinel.sensors.position_nm[0], 123456789);
  bus.set_link_down(true);
  EXPECT_EQ(bus.exchange(out, in), rt::bus::BusStatus::link_down);
}

TEST(SimBus, InjectedDriveFaultIsReportedInStatuswordAndErrorCode) {
  SimBus bus(twin_test::quiet_parameters());
  rt::bus::ProcessOutputs out{};
  rt::bus::ProcessInputs in{};
  bus.inject_drive_fault(DriveIndex::levitation_nd, 0x7500);
  bus.exchange(out, in);
  bus.exchange(out, in);
  EXPECT_EQ(in.drives[2].statusword & sw::mask_short, sw::fault);
  EXPECT_EQ(in.drives[2].error_code, 0x7500);
  EXPECT_EQ(in.drives[1].statusword & sw::mask_short, sw::switch_on_disabled);
  bus.set_sensor_invalid_mask(0x0004);
  bus.exchange(out, in);
  bus.exchange(out, in);
  EXPECT_EQ(in.sensors.status, 0x0004);
}

TEST(SimBus, WallClockModeStepsOnlyOnAdvanceCarryingTheRemainder) {
  SimBus bus(twin_test::quiet_parameters(), StepMode::on_advance);
  rt::bus::ProcessOutputs out{};
  rt::bus::ProcessInputs in{};
  bus.exchange(out, in);
  bus.exchange(out, in);
  EXPECT_EQ(bus.twin().cycle_count(), 0u);
  bus.advance_virtual_time(125e-6);
  EXPECT_EQ(bus.twin().cycle_count(), 2u);
  bus.advance_virtual_time(125e-6);
  EXPECT_EQ(bus.twin().cycle_count(), 5u);
}

TEST(DigitalTwin, RejectsBadParametersNamingTheField) {
  auto p = twin_test::quiet_parameters();
  p.levitation_drive.current_sample_time_s = 30e-6;  // does not divide 50 µs
  try {
    rt::twin::DigitalTwin twin(p);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("levitation_drive.current_sample_time_s"), std::string::npos) << e.what();
  }
  auto q = twin_test::quiet_parameters();
  q.rotor.mass_kg = -1.0;
  EXPECT_THROW(rt::twin::DigitalTwin{q}, std::invalid_argument);
}

TEST(SimBus, ShortWorkingCounterDeliversOutputsButNotInputs) {
  SimBus bus(twin_test::quiet_parameters());
  rt::bus::ProcessOutputs out{};
  rt::bus::ProcessInputs in{};
  bus.exchange(out, in);
  rt::bus::ProcessInputs sentinel{};
  sentinel.sensors.position_nm[0] = 123456789;
  out.drives[1].controlword = rt::bus::controlword::shutdown;
  bus.short_working_counter(1);
  EXPECT_EQ(bus.exchange(out, sentinel), rt::bus::BusStatus::working_counter_low);
  EXPECT_EQ(sentinel.sensors.position_nm[0], 123456789);
  EXPECT_EQ(bus.exchange(out, in), rt::bus::BusStatus::ok);
  EXPECT_EQ(in.drives[1].statusword & sw::mask_long, sw::ready_to_switch_on);  // the shutdown arrived
}

TEST(SimBus, SlaveOutOfOpGivesItsDriveTheSafeOutputs) {
  SimBus bus(twin_test::quiet_parameters());
  rt::bus::ProcessOutputs out{};
  rt::bus::ProcessInputs in{};
  for (std::uint16_t cw : {rt::bus::controlword::shutdown, rt::bus::controlword::switch_on,
                           rt::bus::controlword::enable_operation, rt::bus::controlword::enable_operation}) {
    out.drives[1].controlword = out.drives[2].controlword = cw;
    bus.exchange(out, in);
  }
  ASSERT_EQ(in.drives[1].statusword & sw::mask_long, sw::operation_enabled);
  bus.slave_out_of_op(DriveIndex::levitation_d, 2);
  EXPECT_EQ(bus.exchange(out, in), rt::bus::BusStatus::slave_not_op);
  EXPECT_EQ(bus.exchange(out, in), rt::bus::BusStatus::slave_not_op);
  EXPECT_EQ(bus.exchange(out, in), rt::bus::BusStatus::ok);
  EXPECT_EQ(in.drives[1].statusword & sw::mask_short, sw::switch_on_disabled);  // disable voltage reached it
  EXPECT_EQ(in.drives[2].statusword & sw::mask_long, sw::operation_enabled);    // the others kept theirs
}

TEST(SimBus, DrivesApplyTheSafeOutputsAfterTheWatchdogWithoutFrames) {
  SimBus bus(twin_test::quiet_parameters());
  rt::bus::ProcessOutputs out{};
  rt::bus::ProcessInputs in{};
  for (std::uint16_t cw : {rt::bus::controlword::shutdown, rt::bus::controlword::switch_on,
                           rt::bus::controlword::enable_operation, rt::bus::controlword::enable_operation}) {
    out.drives[1].controlword = cw;
    bus.exchange(out, in);
  }
  bus.set_link_down(true);
  const int watchdog_cycles = 2000;  // 100 ms at 50 µs
  for (int k = 0; k < watchdog_cycles; ++k) bus.exchange(out, in);
  EXPECT_EQ(bus.twin().drive_state(DriveIndex::levitation_d), rt::twin::Cia402State::operation_enabled);
  for (int k = 0; k < 3; ++k) bus.exchange(out, in);
  EXPECT_EQ(bus.twin().drive_state(DriveIndex::levitation_d), rt::twin::Cia402State::switch_on_disabled);
  EXPECT_EQ(bus.plant_time(), rt::bus::PlantTime::per_exchange);
  EXPECT_EQ(SimBus(twin_test::quiet_parameters(), StepMode::on_advance).plant_time(), rt::bus::PlantTime::continuous);
}
