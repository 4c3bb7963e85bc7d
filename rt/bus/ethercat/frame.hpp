#pragma once
/// @file
/// EtherCAT frame codec: Ethernet II header (EtherType 0x88A4), the 2-byte EtherCAT header and a
/// list of datagrams, each `header(10 B) | data(len) | working counter(2 B)`.
///
/// Wire layout (all fields little-endian except the Ethernet header):
///   Ethernet: dst MAC(6) src MAC(6) EtherType(2, big-endian 0x88A4)
///   EtherCAT header: bits 0..10 length of the datagram list, bit 11 reserved, bits 12..15 type (1)
///   Datagram: cmd(1) idx(1) address(4: ADP|ADO or 32-bit logical) len(2: bits 0..10 length,
///             bit 14 circulated, bit 15 "more datagrams follow") irq(2) data(len) wkc(2)
/// The builder writes into a fixed buffer and the parser produces views into the caller's buffer:
/// neither allocates, so both are usable on the realtime path.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace rt::bus::ethercat {

inline constexpr std::uint16_t kEtherType = 0x88A4;
/// The master sends every frame to the broadcast address; the slaves pass it on along the ring.
inline constexpr std::array<std::uint8_t, 6> kBroadcastMac = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
inline constexpr std::size_t kEthernetHeaderBytes = 14;
inline constexpr std::size_t kEcatHeaderBytes = 2;
inline constexpr std::size_t kDatagramHeaderBytes = 10;
inline constexpr std::size_t kWorkingCounterBytes = 2;
inline constexpr std::size_t kDatagramOverheadBytes = kDatagramHeaderBytes + kWorkingCounterBytes;
inline constexpr std::size_t kMinFrameBytes = 60;    ///< Ethernet minimum without FCS (short frames are padded)
inline constexpr std::size_t kMaxFrameBytes = 1514;  ///< Ethernet maximum without FCS
inline constexpr std::size_t kMaxDatagramDataBytes = 0x7FF;
inline constexpr std::size_t kMaxDatagrams = 48;     ///< more than any frame this master builds

/// Datagram commands (ETG.1000.4 table 9).
enum class Command : std::uint8_t {
  nop = 0, aprd = 1, apwr = 2, aprw = 3, fprd = 4, fpwr = 5, fprw = 6, brd = 7, bwr = 8, brw = 9,
  lrd = 10, lwr = 11, lrw = 12, armw = 13, frmw = 14,
};
const char* to_string(Command command);

/// A parsed datagram: a view into the frame buffer it was parsed from.
struct Datagram {
  Command command = Command::nop;
  std::uint8_t index = 0;
  std::uint32_t address = 0;  ///< ADP | ADO << 16 for position/node/broadcast commands; logical otherwise
  std::uint16_t length = 0;   ///< data bytes
  bool circulated = false;
  std::uint16_t irq = 0;
  std::uint8_t* data = nullptr;     ///< `length` bytes inside the frame
  std::uint8_t* wkc_ptr = nullptr;  ///< the 2-byte working counter inside the frame

  std::uint16_t adp() const { return static_cast<std::uint16_t>(address & 0xFFFFu); }
  std::uint16_t ado() const { return static_cast<std::uint16_t>(address >> 16); }
  std::uint16_t wkc() const;
  void set_wkc(std::uint16_t wkc) const;
  void set_adp(std::uint16_t adp);  ///< also rewrites the address bytes in the frame
 private:
  friend class FrameParser;
  std::uint8_t* header_ = nullptr;
};

/// Why a frame was rejected. Every malformed input maps to one of these; none crashes.
enum class ParseError : std::uint8_t {
  ok = 0,
  too_short,             ///< shorter than Ethernet + EtherCAT headers
  wrong_ethertype,       ///< not 0x88A4 (VLAN tags are not supported)
  wrong_type,            ///< EtherCAT header type is not 1 (datagrams)
  length_exceeds_frame,  ///< EtherCAT header length runs past the received bytes
  datagram_truncated,    ///< a datagram header, data or working counter runs past the list
  too_many_datagrams,    ///< more than kMaxDatagrams
  trailing_bytes,        ///< the last datagram ends before the list length says
  empty,                 ///< no datagram at all
};
const char* to_string(ParseError error);

/// Result of parsing one frame: up to kMaxDatagrams views, in wire order.
struct ParsedFrame {
  std::array<Datagram, kMaxDatagrams> datagrams{};
  std::size_t count = 0;
  std::array<std::uint8_t, 6> source_mac{};
  std::array<std::uint8_t, 6> destination_mac{};
};

/// Parses `frame` (the bytes after the Ethernet preamble, without FCS) into views. On error
/// `out.count` is 0 and nothing is written to `frame`.
class FrameParser {
 public:
  static ParseError parse(std::span<std::uint8_t> frame, ParsedFrame& out);
};

/// A datagram as the caller of `FrameBuilder::add` asked for it, kept before it is encoded.
struct DatagramRequest {
  Command command = Command::nop;
  std::uint8_t index = 0;
  std::uint32_t address = 0;  ///< ADP | ADO << 16, or the logical address
  std::uint16_t length = 0;
};

/// Sees every frame `FrameBuilder::finish` completes, as the datagrams its caller asked for: the
/// master's intent, which a test compares with an independent decoder's reading of the wire
/// (tests/integration/ethercat/test_wire_format.cpp). Process-wide and off by default; an observer
/// runs inside the realtime cycle, so it must not allocate, lock or block.
class FrameObserver {
 public:
  virtual ~FrameObserver() = default;
  virtual void frame_finished(std::span<const DatagramRequest> datagrams) = 0;
};
/// Installs `observer` (nullptr: none). Not for the realtime thread; the observer must outlive its use.
void set_frame_observer(FrameObserver* observer);

/// Builds a frame into its own fixed buffer.
class FrameBuilder {
 public:
  /// Starts a new frame with the given MAC addresses (the master uses broadcast as destination).
  void begin(const std::array<std::uint8_t, 6>& destination, const std::array<std::uint8_t, 6>& source);
  /// Appends a datagram; `data` may be null (zero-filled). Returns a pointer to the data bytes in
  /// the buffer, or nullptr when the frame would exceed kMaxFrameBytes or kMaxDatagrams.
  std::uint8_t* add(Command command, std::uint8_t index, std::uint32_t address, std::uint16_t length,
                    const std::uint8_t* data = nullptr);
  std::uint8_t* add(Command command, std::uint8_t index, std::uint16_t adp, std::uint16_t ado, std::uint16_t length,
                    const std::uint8_t* data = nullptr) {
    return add(command, index, static_cast<std::uint32_t>(adp) | (static_cast<std::uint32_t>(ado) << 16), length, data);
  }
  /// Writes the EtherCAT header and the "more" bits, pads to the Ethernet minimum; returns the frame.
  std::span<const std::uint8_t> finish();
  std::size_t datagram_count() const { return count_; }

 private:
  std::array<std::uint8_t, kMaxFrameBytes> buffer_{};
  std::array<DatagramRequest, kMaxDatagrams> requests_{};  // what `add` was asked, for a FrameObserver
  std::size_t size_ = 0;
  std::size_t count_ = 0;
  std::size_t last_header_ = 0;
};

// Little-endian helpers for register contents.
inline std::uint16_t get_u16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
inline std::uint32_t get_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
inline void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

}  // namespace rt::bus::ethercat
