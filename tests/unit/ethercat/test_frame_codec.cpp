#include <gtest/gtest.h>

#include <vector>

#include "rt/bus/ethercat/frame.hpp"

using namespace rt::bus::ethercat;

namespace {
const std::array<std::uint8_t, 6> kDst = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
const std::array<std::uint8_t, 6> kSrc = {0x02, 0x00, 0x00, 0x00, 0x00, 0x01};

std::vector<std::uint8_t> two_datagram_frame() {
  FrameBuilder b;
  b.begin(kDst, kSrc);
  const std::uint8_t payload[2] = {0x34, 0x12};
  b.add(Command::brd, 0x05, 0x0000, 0x0130, 2);
  b.add(Command::fpwr, 0x06, 0x1001, 0x0120, 2, payload);
  auto f = b.finish();
  return {f.begin(), f.end()};
}
}  // namespace

TEST(FrameCodec, BuildsTheExactWireBytes) {
  const auto f = two_datagram_frame();
  // Hand-assembled per ETG.1000.4: Ethernet header, EtherCAT header (length 28 = 2 * (10 + 2 + 2), type 1),
  // BRD with the "more" bit, FPWR as last datagram; padded to 60 bytes.
  const std::vector<std::uint8_t> expected = {
      0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x02, 0x00, 0x00, 0x00, 0x00, 0x01, 0x88, 0xA4,  // Ethernet
      0x1C, 0x10,                                                                        // 28 | type 1 << 12
      0x07, 0x05, 0x00, 0x00, 0x30, 0x01, 0x02, 0x80, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // BRD 0x0130 len 2 more
      0x05, 0x06, 0x01, 0x10, 0x20, 0x01, 0x02, 0x00, 0x00, 0x00, 0x34, 0x12, 0x00, 0x00,  // FPWR 0x1001:0x0120
  };
  ASSERT_EQ(f.size(), 60u);
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(f[i], expected[i]) << "byte " << i;
  for (std::size_t i = expected.size(); i < f.size(); ++i) EXPECT_EQ(f[i], 0) << "padding byte " << i;
}

TEST(FrameCodec, ParsesWhatItBuilds) {
  auto f = two_datagram_frame();
  ParsedFrame p;
  ASSERT_EQ(FrameParser::parse(f, p), ParseError::ok);
  ASSERT_EQ(p.count, 2u);
  EXPECT_EQ(p.datagrams[0].command, Command::brd);
  EXPECT_EQ(p.datagrams[0].index, 5);
  EXPECT_EQ(p.datagrams[0].ado(), 0x0130);
  EXPECT_EQ(p.datagrams[0].length, 2);
  EXPECT_EQ(p.datagrams[1].command, Command::fpwr);
  EXPECT_EQ(p.datagrams[1].adp(), 0x1001);
  EXPECT_EQ(p.datagrams[1].ado(), 0x0120);
  EXPECT_EQ(get_u16(p.datagrams[1].data), 0x1234);
  EXPECT_EQ(p.datagrams[1].wkc(), 0);
  EXPECT_EQ(p.source_mac, kSrc);
  p.datagrams[1].set_wkc(3);
  EXPECT_EQ(f[16 + 14 + 12], 3);  // the WKC bytes in the frame itself
}

TEST(FrameCodec, LogicalAddressIs32Bit) {
  FrameBuilder b;
  b.begin(kDst, kSrc);
  b.add(Command::lrw, 1, 0x00010000u, 136);
  auto s = b.finish();
  std::vector<std::uint8_t> f(s.begin(), s.end());
  ParsedFrame p;
  ASSERT_EQ(FrameParser::parse(f, p), ParseError::ok);
  EXPECT_EQ(p.datagrams[0].address, 0x00010000u);
  EXPECT_EQ(p.datagrams[0].length, 136);
  EXPECT_EQ(f.size(), 14u + 2 + 10 + 136 + 2);
}

TEST(FrameCodec, EveryTruncationIsRejected) {
  const auto full = two_datagram_frame();
  const std::size_t real = 14 + 2 + 28;
  for (std::size_t n = 0; n < real; ++n) {
    std::vector<std::uint8_t> f(full.begin(), full.begin() + static_cast<long>(n));
    ParsedFrame p;
    EXPECT_NE(FrameParser::parse(f, p), ParseError::ok) << "prefix of " << n << " bytes";
    EXPECT_EQ(p.count, 0u);
  }
  std::vector<std::uint8_t> exact(full.begin(), full.begin() + static_cast<long>(real));
  ParsedFrame p;
  EXPECT_EQ(FrameParser::parse(exact, p), ParseError::ok);  // padding is optional
}

TEST(FrameCodec, MalformedHeadersAreRejectedWithTheirReason) {
  ParsedFrame p;
  auto f = two_datagram_frame();
  f[13] = 0x00;  // EtherType 0x8800
  EXPECT_EQ(FrameParser::parse(f, p), ParseError::wrong_ethertype);
  f = two_datagram_frame();
  f[15] = 0x20;  // type 2
  EXPECT_EQ(FrameParser::parse(f, p), ParseError::wrong_type);
  f = two_datagram_frame();
  f[14] = 0xFF;
  f[15] = 0x17;  // length 0x7FF > frame
  EXPECT_EQ(FrameParser::parse(f, p), ParseError::length_exceeds_frame);
  f = two_datagram_frame();
  f[16 + 14 + 7] |= 0x80;  // "more" on the last datagram, nothing follows
  EXPECT_EQ(FrameParser::parse(f, p), ParseError::datagram_truncated);
  f = two_datagram_frame();
  f[16 + 6] = 0x30;  // first datagram claims 0x30 data bytes: runs past the list
  EXPECT_EQ(FrameParser::parse(f, p), ParseError::datagram_truncated);
  f = two_datagram_frame();
  f[14] = 0x1E;  // list length 30: two bytes beyond the last datagram
  EXPECT_EQ(FrameParser::parse(f, p), ParseError::trailing_bytes);
  f = two_datagram_frame();
  f[14] = 0x00;
  f[15] = 0x10;  // empty list
  EXPECT_EQ(FrameParser::parse(f, p), ParseError::empty);
}

TEST(FrameCodec, BuilderRefusesOverfullFrames) {
  FrameBuilder b;
  b.begin(kDst, kSrc);
  EXPECT_NE(b.add(Command::lrd, 0, 0u, 1400), nullptr);
  EXPECT_EQ(b.add(Command::lrd, 0, 0u, 100), nullptr);  // 14 + 2 + 1412 + 112 > 1514
  EXPECT_EQ(b.datagram_count(), 1u);
  FrameBuilder c;
  c.begin(kDst, kSrc);
  for (std::size_t i = 0; i < kMaxDatagrams; ++i) ASSERT_NE(c.add(Command::nop, 0, 0u, 0), nullptr);
  EXPECT_EQ(c.add(Command::nop, 0, 0u, 0), nullptr);
  auto s = c.finish();
  std::vector<std::uint8_t> f(s.begin(), s.end());
  ParsedFrame p;
  EXPECT_EQ(FrameParser::parse(f, p), ParseError::ok);
  EXPECT_EQ(p.count, kMaxDatagrams);
}

TEST(FrameCodec, TooManyDatagramsRejected) {
  // 49 empty datagrams, hand-built: the parser stops at kMaxDatagrams.
  std::vector<std::uint8_t> f = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 2, 0, 0, 0, 0, 1, 0x88, 0xA4, 0, 0};
  const std::size_t n = kMaxDatagrams + 1;
  const std::size_t len = n * 12;
  put_u16(&f[14], static_cast<std::uint16_t>(len | 0x1000));
  for (std::size_t i = 0; i < n; ++i) {
    std::uint8_t d[12] = {0};
    if (i + 1 < n) d[7] = 0x80;
    f.insert(f.end(), d, d + 12);
  }
  ParsedFrame p;
  EXPECT_EQ(FrameParser::parse(f, p), ParseError::too_many_datagrams);
  EXPECT_EQ(p.count, 0u);
}
