// Random and mutated frames through the parser and through the emulated slaves: nothing may crash,
// read or write out of bounds (the sanitizer build checks), and every accepted frame must be
// internally consistent.
#include <gtest/gtest.h>

#include <chrono>
#include <random>
#include <vector>

#include "rt/bus/ethercat/frame.hpp"
#include "rt/bus/ethercat/slave_segment.hpp"
#include "tests/support/ethercat_machine_config.hpp"

using namespace rt::bus::ethercat;

TEST(FrameFuzz, RandomAndMutatedFramesNeverBreakParserOrSlaves) {
  std::mt19937_64 rng(12345);
  SlaveSegment segment(ecat_test::machine_config(), nullptr);
  FrameBuilder b;
  std::vector<std::uint8_t> frame;
  std::size_t accepted = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(1500);
  std::size_t iterations = 0;
  while (std::chrono::steady_clock::now() < until) {
    ++iterations;
    if (rng() % 2 == 0) {  // a structurally valid frame with random commands and addresses, then mutated
      b.begin({0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}, {2, 0, 0, 0, 0, 1});
      const int n = 1 + static_cast<int>(rng() % 6);
      for (int i = 0; i < n; ++i) {
        const auto cmd = static_cast<Command>(rng() % 16);
        const auto length = static_cast<std::uint16_t>(rng() % 300);
        b.add(cmd, static_cast<std::uint8_t>(rng()), static_cast<std::uint32_t>(rng()), length);
      }
      auto s = b.finish();
      frame.assign(s.begin(), s.end());
      const int flips = static_cast<int>(rng() % 4);
      for (int i = 0; i < flips; ++i) frame[rng() % frame.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
      if (rng() % 4 == 0) frame.resize(rng() % (frame.size() + 1));
    } else {  // pure noise with a plausible header
      frame.resize(rng() % 200);
      for (auto& byte : frame) byte = static_cast<std::uint8_t>(rng());
      if (frame.size() >= 16) {
        frame[12] = 0x88;
        frame[13] = 0xA4;
        frame[15] = static_cast<std::uint8_t>((frame[15] & 0x07) | 0x10);
      }
    }
    ParsedFrame p;
    if (FrameParser::parse(frame, p) == ParseError::ok) {
      ++accepted;
      const std::uint8_t* begin = frame.data();
      const std::uint8_t* end = frame.data() + frame.size();
      for (std::size_t i = 0; i < p.count; ++i) {
        ASSERT_GE(p.datagrams[i].data, begin);
        ASSERT_LE(p.datagrams[i].wkc_ptr + 2, end);
        ASSERT_EQ(p.datagrams[i].wkc_ptr, p.datagrams[i].data + p.datagrams[i].length);
      }
    } else {
      ASSERT_EQ(p.count, 0u);
    }
    segment.process(frame);  // register writes at random addresses included
  }
  EXPECT_GT(iterations, 1000u);
  EXPECT_GT(accepted, 100u);  // the generator does reach the slaves
  EXPECT_EQ(segment.frames_processed(), accepted);
}
