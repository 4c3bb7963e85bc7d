// The emulated slaves against the rules of ETG.1000.4 (working counters, addressing) and
// ETG.1000.6 (AL state machine and status codes), driven with hand-built frames.
#include <gtest/gtest.h>

#include <vector>

#include "rt/bus/ethercat/master.hpp"
#include "rt/bus/ethercat/sii.hpp"
#include "rt/bus/ethercat/slave_segment.hpp"
#include "tests/support/ethercat_machine_config.hpp"

using namespace rt::bus::ethercat;

namespace {
struct Segment {
  EthercatConfig config = ecat_test::machine_config();
  SlaveSegment segment{config, nullptr};
  FrameBuilder builder;
  std::vector<std::uint8_t> frame;
  ParsedFrame parsed;

  // Sends one datagram through the segment; returns its WKC and leaves the data in `data`.
  int one(Command cmd, std::uint16_t adp, std::uint16_t ado, std::vector<std::uint8_t>& data) {
    builder.begin({0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}, {2, 0, 0, 0, 0, 1});
    builder.add(cmd, 1, adp, ado, static_cast<std::uint16_t>(data.size()), data.data());
    auto s = builder.finish();
    frame.assign(s.begin(), s.end());
    if (!segment.process(frame)) return -1;
    if (FrameParser::parse(frame, parsed) != ParseError::ok) return -2;
    data.assign(parsed.datagrams[0].data, parsed.datagrams[0].data + parsed.datagrams[0].length);
    return parsed.datagrams[0].wkc();
  }
  int write16(Command cmd, std::uint16_t adp, std::uint16_t ado, std::uint16_t v) {
    std::vector<std::uint8_t> d = {static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8)};
    return one(cmd, adp, ado, d);
  }
  std::uint16_t read16(std::uint16_t station, std::uint16_t ado) {
    std::vector<std::uint8_t> d(2, 0);
    EXPECT_EQ(one(Command::fprd, station, ado, d), 1);
    return get_u16(d.data());
  }
  void assign_addresses() {
    for (std::uint16_t p = 0; p < 6; ++p) {
      ASSERT_EQ(write16(Command::apwr, static_cast<std::uint16_t>(0x10000 - p), reg::station_address,
                        static_cast<std::uint16_t>(kFirstStationAddress + p)), 1);
    }
  }
  void map_all() {
    for (std::size_t p = 0; p < 6; ++p) {
      SlaveMapping m = slave_mapping(config.slaves[p], config.logical_base);
      std::vector<std::uint8_t> sm(m.sync_managers.begin(), m.sync_managers.end());
      std::vector<std::uint8_t> fm(m.fmmus.begin(), m.fmmus.end());
      const auto station = static_cast<std::uint16_t>(kFirstStationAddress + p);
      ASSERT_EQ(one(Command::fpwr, station, 0x0810, sm), 1);
      ASSERT_EQ(one(Command::fpwr, station, 0x0600, fm), 1);
    }
  }
  void all_to(AlState s) { ASSERT_EQ(write16(Command::bwr, 0, reg::al_control, static_cast<std::uint16_t>(s)), 6); }
};
}  // namespace

TEST(EmulatedEsc, BroadcastReadCountsEverySlaveAndOrsTheData) {
  Segment s;
  std::vector<std::uint8_t> d(2, 0);
  EXPECT_EQ(s.one(Command::brd, 0, reg::al_status, d), 6);
  EXPECT_EQ(get_u16(d.data()), 0x0001);  // all INIT
  EXPECT_EQ(s.parsed.datagrams[0].adp(), 6);  // every slave incremented ADP
  s.segment.slave(3).inject_error(AlState::init, 0x0011);
  d.assign(2, 0);
  s.one(Command::brd, 0, reg::al_status, d);
  EXPECT_EQ(get_u16(d.data()), 0x0011);  // OR of 0x01 and 0x11
}

TEST(EmulatedEsc, AutoIncrementAddressesExactlyOneSlave) {
  Segment s;
  s.assign_addresses();
  for (std::uint16_t p = 0; p < 6; ++p) EXPECT_EQ(s.segment.slave(p).station_address(), kFirstStationAddress + p);
  std::vector<std::uint8_t> d(2, 0);
  EXPECT_EQ(s.one(Command::aprd, static_cast<std::uint16_t>(0x10000 - 6), reg::station_address, d), 0);  // no 7th slave
  EXPECT_EQ(s.one(Command::fprd, 0x1004, reg::station_address, d), 1);
  EXPECT_EQ(get_u16(d.data()), 0x1004);
  EXPECT_EQ(s.one(Command::fprd, 0x2000, reg::station_address, d), 0);  // nobody has that address
}

TEST(EmulatedEsc, ReadWriteCommandsCountThree) {
  Segment s;
  s.assign_addresses();
  std::vector<std::uint8_t> d = {0xAA, 0x55};
  EXPECT_EQ(s.one(Command::fprw, 0x1002, 0x0F80, d), 3);  // user RAM-like register area
  EXPECT_EQ(get_u16(d.data()), 0x0000);                   // old contents came back
  EXPECT_EQ(s.read16(0x1002, 0x0F80), 0x55AA);
  d = {1, 0};
  EXPECT_EQ(s.one(Command::brw, 0, 0x0F82, d), 18);  // 6 slaves x 3
}

TEST(EmulatedEsc, FrmwReferenceReadsOthersWrite) {
  Segment s;
  s.assign_addresses();
  std::vector<std::uint8_t> d = {0x11, 0x22};
  s.one(Command::fpwr, 0x1001, 0x0F90, d);  // reference slave holds 0x2211
  d = {0, 0};
  EXPECT_EQ(s.one(Command::frmw, 0x1001, 0x0F90, d), 6);
  EXPECT_EQ(get_u16(d.data()), 0x2211);
  for (std::uint16_t p = 1; p < 6; ++p) EXPECT_EQ(s.read16(static_cast<std::uint16_t>(0x1001 + p), 0x0F90), 0x2211);
}

TEST(EmulatedEsc, ReadOnlyRegistersIgnoreWrites) {
  Segment s;
  s.assign_addresses();
  EXPECT_EQ(s.write16(Command::fpwr, 0x1001, reg::al_status, 0x0008), 1);  // acknowledged but not applied
  EXPECT_EQ(s.read16(0x1001, reg::al_status), 0x0001);
}

TEST(EmulatedEsc, SiiCarriesTheConfiguredIdentity) {
  Segment s;
  s.assign_addresses();
  std::vector<std::uint8_t> cmd = {0x00, 0x01, sii::word_vendor, 0x00, 0x00, 0x00};
  ASSERT_EQ(s.one(Command::fpwr, 0x1003, reg::sii_control, cmd), 1);
  EXPECT_EQ(s.read16(0x1003, reg::sii_control) & reg::sii_busy, 0);
  std::vector<std::uint8_t> data(8, 0);
  ASSERT_EQ(s.one(Command::fprd, 0x1003, reg::sii_data, data), 1);
  EXPECT_EQ(get_u32(data.data()), 0x00000B1Cu);
  EXPECT_EQ(get_u32(data.data() + 4), 0x00402001u);
  const auto image = sii::build(s.config.slaves[2]);
  EXPECT_EQ(image[sii::word_serial], 3);
  // CRC-8 (poly 0x07, init 0xFF) reference value of "123456789", computed independently.
  const std::uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(sii::config_area_crc(check, sizeof check), 0xFB);
  std::uint8_t area[14];
  for (int i = 0; i < 7; ++i) {
    area[2 * i] = static_cast<std::uint8_t>(image[static_cast<std::size_t>(i)]);
    area[2 * i + 1] = static_cast<std::uint8_t>(image[static_cast<std::size_t>(i)] >> 8);
  }
  EXPECT_EQ(image[7], sii::config_area_crc(area, 14));
  // Beyond the image: error bit, data 0xFFFF.
  cmd = {0x00, 0x01, 0xF0, 0x0F, 0x00, 0x00};
  s.one(Command::fpwr, 0x1003, reg::sii_control, cmd);
  EXPECT_NE(s.read16(0x1003, reg::sii_control) & reg::sii_error_command, 0);
}

TEST(EmulatedEsc, AlStateMachineRefusesSkipsAndBadConfigurationWithCodes) {
  Segment s;
  s.assign_addresses();
  // INIT -> OP is not a valid transition.
  s.write16(Command::fpwr, 0x1002, reg::al_control, 0x0008);
  EXPECT_EQ(s.read16(0x1002, reg::al_status), 0x0011);
  EXPECT_EQ(s.read16(0x1002, reg::al_status_code), al_code::invalid_state_change);
  // Without acknowledge the error blocks every request.
  s.write16(Command::fpwr, 0x1002, reg::al_control, 0x0002);
  EXPECT_EQ(s.read16(0x1002, reg::al_status), 0x0011);
  // Ack + PRE-OP.
  s.write16(Command::fpwr, 0x1002, reg::al_control, 0x0012);
  EXPECT_EQ(s.read16(0x1002, reg::al_status), 0x0002);
  EXPECT_EQ(s.read16(0x1002, reg::al_status_code), 0);
  // SAFE-OP without SyncManagers: invalid output configuration (drive) / input configuration (sensor).
  s.write16(Command::fpwr, 0x1002, reg::al_control, 0x0004);
  EXPECT_EQ(s.read16(0x1002, reg::al_status), 0x0012);
  EXPECT_EQ(s.read16(0x1002, reg::al_status_code), al_code::invalid_output_config);
  s.write16(Command::fpwr, 0x1001, reg::al_control, 0x0002);
  s.write16(Command::fpwr, 0x1001, reg::al_control, 0x0004);
  EXPECT_EQ(s.read16(0x1001, reg::al_status_code), al_code::invalid_input_config);
  // Wrong SM3 length on the sensor -> input configuration again.
  s.write16(Command::fpwr, 0x1001, reg::al_control, 0x0012);
  std::vector<std::uint8_t> sm3 = {0x00, 0x11, 25, 0, kSmControlInputs, 0, 1, 0};
  s.one(Command::fpwr, 0x1001, 0x0818, sm3);
  s.write16(Command::fpwr, 0x1001, reg::al_control, 0x0004);
  EXPECT_EQ(s.read16(0x1001, reg::al_status_code), al_code::invalid_input_config);
  sm3[2] = 26;
  s.write16(Command::fpwr, 0x1001, reg::al_control, 0x0012);
  s.one(Command::fpwr, 0x1001, 0x0818, sm3);
  s.write16(Command::fpwr, 0x1001, reg::al_control, 0x0004);
  EXPECT_EQ(s.read16(0x1001, reg::al_status), 0x0004);
  // Unknown and bootstrap requests.
  s.write16(Command::fpwr, 0x1003, reg::al_control, 0x0005);
  EXPECT_EQ(s.read16(0x1003, reg::al_status_code), al_code::unknown_state);
  s.write16(Command::fpwr, 0x1004, reg::al_control, 0x0003);
  EXPECT_EQ(s.read16(0x1004, reg::al_status_code), al_code::bootstrap_not_supported);
  // Downward transitions always allowed.
  s.write16(Command::fpwr, 0x1001, reg::al_control, 0x0001);
  EXPECT_EQ(s.read16(0x1001, reg::al_status), 0x0001);
}

TEST(EmulatedEsc, LrwWorkingCounterFollowsStateAndFmmus) {
  Segment s;
  s.assign_addresses();
  s.all_to(AlState::pre_op);
  s.map_all();
  std::vector<std::uint8_t> image(kLogicalImageBytes, 0);
  EXPECT_EQ(s.one(Command::lrw, 0x0000, 0x0001, image), 0);  // PRE-OP: no process data
  s.all_to(AlState::safe_op);
  for (std::size_t p = 0; p < 6; ++p) ASSERT_EQ(s.segment.slave(p).state(), AlState::safe_op) << p;
  // Put a marker into the sensor's input area: it must appear at its logical place.
  s.segment.slave(0).inputs()[0] = 0x5A;
  image.assign(kLogicalImageBytes, 0);
  EXPECT_EQ(s.one(Command::lrw, 0x0000, 0x0001, image), 6);  // SAFE-OP: 6 reads, outputs disabled
  EXPECT_EQ(image[logical_layout(SlaveRole::sensor).input_offset], 0x5A);
  s.all_to(AlState::op);
  image.assign(kLogicalImageBytes, 0);
  image[logical_layout(SlaveRole::torque_d).output_offset] = 0x0F;
  EXPECT_EQ(s.one(Command::lrw, 0x0000, 0x0001, image), 16);  // 5 drives x 3 + sensor x 1
  EXPECT_EQ(s.segment.slave(4).outputs()[0], 0x0F);            // torque_d is wire position 4
  image.assign(kLogicalImageBytes, 0);
  EXPECT_EQ(s.one(Command::lrd, 0x0000, 0x0001, image), 6);
  image.assign(kOutputImageBytes, 0);
  EXPECT_EQ(s.one(Command::lwr, 0x0000, 0x0001, image), 5);
  // A datagram that only overlaps the sensor's inputs.
  std::vector<std::uint8_t> part(4, 0);
  EXPECT_EQ(s.one(Command::lrd, static_cast<std::uint16_t>(logical_layout(SlaveRole::sensor).input_offset), 0x0001, part), 1);
  EXPECT_EQ(part[0], 0x5A);
  // A bypassed slave drops out of the count.
  s.segment.slave(2).set_bypassed(true);
  image.assign(kLogicalImageBytes, 0);
  EXPECT_EQ(s.one(Command::lrw, 0x0000, 0x0001, image), 13);
}

TEST(EmulatedEsc, WatchdogDropsToSafeOpWithoutOutputs) {
  Segment s;
  s.assign_addresses();
  s.all_to(AlState::pre_op);
  s.map_all();
  s.all_to(AlState::safe_op);
  s.all_to(AlState::op);
  std::vector<std::uint8_t> image(kLogicalImageBytes, 0);
  s.segment.advance_time(0.06);
  s.one(Command::lrw, 0x0000, 0x0001, image);  // refreshes the watchdog
  s.segment.advance_time(0.06);
  EXPECT_EQ(s.segment.slave(1).state(), AlState::op);
  s.segment.advance_time(0.05);
  EXPECT_EQ(s.segment.slave(1).state(), AlState::safe_op);
  EXPECT_TRUE(s.segment.slave(1).error());
  EXPECT_EQ(s.segment.slave(1).status_code(), al_code::sm_watchdog);
  EXPECT_EQ(s.segment.slave(0).state(), AlState::op);  // the sensor has no outputs, no watchdog
}
