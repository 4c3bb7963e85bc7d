#include <gtest/gtest.h>

#include <cctype>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "rt/telemetry/pretrigger_recorder.hpp"
#include "rt/telemetry/sample.hpp"
#include "rt/telemetry/spsc_ring.hpp"

using namespace rt::telemetry;

TEST(SpscRing, RoundsCapacityAndKeepsFifoOrder) {
  SpscRing<int> ring(5);
  EXPECT_EQ(ring.capacity(), 8u);
  for (int i = 0; i < 8; ++i) EXPECT_TRUE(ring.try_push(i));
  int v = -1;
  for (int i = 0; i < 8; ++i) {
    ASSERT_TRUE(ring.try_pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(ring.try_pop(v));
}

TEST(SpscRing, DropsAndCountsWhenFullNeverOverwrites) {
  SpscRing<int> ring(4);
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(ring.try_push(i));
  EXPECT_FALSE(ring.try_push(99));
  EXPECT_FALSE(ring.try_push(100));
  EXPECT_EQ(ring.dropped(), 2u);
  int v;
  ASSERT_TRUE(ring.try_pop(v));
  EXPECT_EQ(v, 0);  // oldest kept, the drops were the new ones
  EXPECT_TRUE(ring.try_push(4));
  std::vector<int> rest(8);
  EXPECT_EQ(ring.pop_many(rest.data(), rest.size()), 4u);
  EXPECT_EQ(rest[0], 1);
  EXPECT_EQ(rest[3], 4);
}

TEST(SpscRing, TwoThreadsTransferEverySampleInOrderOrCountItDropped) {
  SpscRing<Sample> ring(256);
  constexpr std::uint64_t kCount = 200000;
  std::uint64_t received = 0, last = 0;
  bool ordered = true;
  std::thread consumer([&] {
    Sample s;
    std::uint64_t seen = 0;
    while (true) {
      if (ring.try_pop(s)) {
        if (s.cycle == kCount) break;
        if (seen > 0 && s.cycle <= last) ordered = false;
        last = s.cycle;
        ++seen;
      }
    }
    received = seen;
  });
  Sample s;
  for (std::uint64_t i = 0; i < kCount; ++i) {
    s.cycle = i;
    s.time_s = static_cast<double>(i);
    ring.try_push(s);
  }
  const std::uint64_t drops_before_sentinel = ring.dropped();
  s.cycle = kCount;
  while (!ring.try_push(s)) {
  }
  consumer.join();
  EXPECT_TRUE(ordered);
  // every sample either arrived (in order) or was counted as dropped
  EXPECT_EQ(received + drops_before_sentinel, kCount);
}

TEST(Sample, ChannelTableCoversEveryFieldWithUnits) {
  const auto& ch = channels();
  Sample s;
  s.time_s = 1.5;
  s.cycle = 42;
  s.position_m = {1e-6, 2e-6, 3e-6, 4e-6};
  s.current_meas_dq_a[1][1] = 1.97;
  s.state = 2;
  s.flags = 5;
  EXPECT_DOUBLE_EQ(channel_value(s, 0), 1.5);
  EXPECT_DOUBLE_EQ(channel_value(s, 1), 42.0);
  EXPECT_DOUBLE_EQ(channel_value(s, 5), 4e-6);
  EXPECT_STREQ(ch[16].name, "i_meas_q_nd_a");
  EXPECT_DOUBLE_EQ(channel_value(s, 16), 1.97);
  EXPECT_DOUBLE_EQ(channel_value(s, kChannelCount - 2), 2.0);
  EXPECT_DOUBLE_EQ(channel_value(s, kChannelCount - 1), 5.0);
  for (const auto& c : ch) {
    const std::string name = c.name;
    const std::string unit = c.unit;
    if (!unit.empty()) {
      // the name ends with the unit (rad/s → _rad_s, m → _m)
      std::string suffix = "_" + unit;
      for (auto& chr : suffix) chr = chr == '/' ? '_' : static_cast<char>(std::tolower(static_cast<unsigned char>(chr)));
      EXPECT_EQ(name.substr(name.size() - suffix.size()), suffix) << name;
    }
    EXPECT_LT(c.offset, sizeof(Sample));
  }
}

namespace {
Sample make(std::uint64_t cycle) {
  Sample s;
  s.cycle = cycle;
  s.time_s = static_cast<double>(cycle) * 50e-6;
  return s;
}
}  // namespace

TEST(PretriggerRecorder, FreezesHistoryAndPostWindowInTimeOrder) {
  PretriggerRecorder rec(100, 20, 2);
  for (std::uint64_t k = 0; k < 500; ++k) rec.record(make(k), k == 300 ? TriggerCause::backup_contact : TriggerCause::none);
  EXPECT_EQ(rec.captures(), 1u);
  std::vector<Sample> out;
  CaptureInfo info;
  ASSERT_TRUE(rec.collect(out, info));
  EXPECT_EQ(info.cause, TriggerCause::backup_contact);
  EXPECT_EQ(info.trigger_cycle, 300u);
  EXPECT_EQ(info.pre_samples, 100u);
  EXPECT_EQ(info.post_samples, 20u);
  ASSERT_EQ(out.size(), 120u);
  EXPECT_EQ(out.front().cycle, 200u);
  EXPECT_EQ(out[100].cycle, 300u);
  EXPECT_EQ(out.back().cycle, 319u);
  for (std::size_t i = 1; i < out.size(); ++i) EXPECT_EQ(out[i].cycle, out[i - 1].cycle + 1);
  EXPECT_FALSE(rec.collect(out, info));
}

TEST(PretriggerRecorder, ShortHistoryAndRetriggerInsidePostWindow) {
  PretriggerRecorder rec(100, 20, 2);
  for (std::uint64_t k = 0; k < 60; ++k) {
    TriggerCause c = TriggerCause::none;
    if (k == 30) c = TriggerCause::trip;
    if (k == 35) c = TriggerCause::backup_contact;  // same capture
    rec.record(make(k), c);
  }
  EXPECT_EQ(rec.captures(), 1u);
  std::vector<Sample> out;
  CaptureInfo info;
  ASSERT_TRUE(rec.collect(out, info));
  EXPECT_EQ(info.cause, TriggerCause::trip);
  EXPECT_EQ(info.pre_samples, 30u);
  EXPECT_EQ(out.front().cycle, 0u);
  EXPECT_EQ(out.back().cycle, 49u);
}

TEST(PretriggerRecorder, CountsMissedTriggersWhenAllSlotsWait) {
  PretriggerRecorder rec(10, 5, 2);
  std::uint64_t k = 0;
  for (int trig = 0; trig < 4; ++trig) {
    for (int i = 0; i < 20; ++i, ++k) rec.record(make(k), i == 12 ? TriggerCause::trip : TriggerCause::none);
  }
  EXPECT_EQ(rec.captures(), 2u);
  EXPECT_EQ(rec.missed(), 2u);
  std::vector<Sample> out;
  CaptureInfo info;
  ASSERT_TRUE(rec.collect(out, info));
  EXPECT_EQ(info.sequence, 1u);
  EXPECT_EQ(info.trigger_cycle, 12u);
  // a freed slot lets recording resume
  for (int i = 0; i < 20; ++i, ++k) rec.record(make(k), i == 15 ? TriggerCause::manual : TriggerCause::none);
  EXPECT_EQ(rec.captures(), 3u);
  ASSERT_TRUE(rec.collect(out, info));
  EXPECT_EQ(info.sequence, 2u);
  ASSERT_TRUE(rec.collect(out, info));
  EXPECT_EQ(info.cause, TriggerCause::manual);
  EXPECT_EQ(out[info.pre_samples].cycle, 80u + 15u);
}
