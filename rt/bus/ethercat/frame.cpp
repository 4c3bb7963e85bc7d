#include "rt/bus/ethercat/frame.hpp"

#include <atomic>
#include <cstring>

namespace rt::bus::ethercat {

const char* to_string(Command command) {
  switch (command) {
    case Command::nop: return "NOP";
    case Command::aprd: return "APRD";
    case Command::apwr: return "APWR";
    case Command::aprw: return "APRW";
    case Command::fprd: return "FPRD";
    case Command::fpwr: return "FPWR";
    case Command::fprw: return "FPRW";
    case Command::brd: return "BRD";
    case Command::bwr: return "BWR";
    case Command::brw: return "BRW";
    case Command::lrd: return "LRD";
    case Command::lwr: return "LWR";
    case Command::lrw: return "LRW";
    case Command::armw: return "ARMW";
    case Command::frmw: return "FRMW";
  }
  return "unknown";
}

const char* to_string(ParseError error) {
  switch (error) {
    case ParseError::ok: return "ok";
    case ParseError::too_short: return "frame shorter than Ethernet + EtherCAT headers";
    case ParseError::wrong_ethertype: return "EtherType is not 0x88A4";
    case ParseError::wrong_type: return "EtherCAT header type is not 1";
    case ParseError::length_exceeds_frame: return "EtherCAT length runs past the frame";
    case ParseError::datagram_truncated: return "datagram truncated";
    case ParseError::too_many_datagrams: return "too many datagrams";
    case ParseError::trailing_bytes: return "bytes after the last datagram";
    case ParseError::empty: return "no datagram";
  }
  return "unknown";
}

std::uint16_t Datagram::wkc() const { return get_u16(wkc_ptr); }
void Datagram::set_wkc(std::uint16_t wkc) const { put_u16(wkc_ptr, wkc); }
void Datagram::set_adp(std::uint16_t adp) {
  address = (address & 0xFFFF0000u) | adp;
  put_u16(header_ + 2, adp);
}

ParseError FrameParser::parse(std::span<std::uint8_t> frame, ParsedFrame& out) {
  out.count = 0;
  if (frame.size() < kEthernetHeaderBytes + kEcatHeaderBytes) return ParseError::too_short;
  std::uint8_t* const base = frame.data();
  const std::uint16_t ethertype = static_cast<std::uint16_t>((base[12] << 8) | base[13]);
  if (ethertype != kEtherType) return ParseError::wrong_ethertype;
  const std::uint16_t header = get_u16(base + kEthernetHeaderBytes);
  if ((header >> 12) != 1) return ParseError::wrong_type;
  const std::size_t list_length = header & 0x07FFu;
  const std::size_t list_start = kEthernetHeaderBytes + kEcatHeaderBytes;
  if (list_start + list_length > frame.size()) return ParseError::length_exceeds_frame;
  const std::size_t list_end = list_start + list_length;

  std::size_t pos = list_start;
  std::size_t count = 0;
  bool more = true;
  while (more) {
    if (pos == list_end && count > 0) return ParseError::datagram_truncated;  // "more" set but nothing follows
    if (pos + kDatagramHeaderBytes > list_end) return count == 0 && pos == list_end ? ParseError::empty : ParseError::datagram_truncated;
    if (count == kMaxDatagrams) return ParseError::too_many_datagrams;
    std::uint8_t* h = base + pos;
    const std::uint16_t len_field = get_u16(h + 6);
    const std::size_t length = len_field & 0x07FFu;
    if (pos + kDatagramHeaderBytes + length + kWorkingCounterBytes > list_end) return ParseError::datagram_truncated;
    Datagram& d = out.datagrams[count];
    d.command = static_cast<Command>(h[0]);
    d.index = h[1];
    d.address = get_u32(h + 2);
    d.length = static_cast<std::uint16_t>(length);
    d.circulated = (len_field & 0x4000u) != 0;
    d.irq = get_u16(h + 8);
    d.data = h + kDatagramHeaderBytes;
    d.wkc_ptr = d.data + length;
    d.header_ = h;
    more = (len_field & 0x8000u) != 0;
    pos += kDatagramHeaderBytes + length + kWorkingCounterBytes;
    ++count;
  }
  if (pos != list_end) return ParseError::trailing_bytes;
  std::memcpy(out.destination_mac.data(), base, 6);
  std::memcpy(out.source_mac.data(), base + 6, 6);
  out.count = count;
  return ParseError::ok;
}

namespace {
std::atomic<FrameObserver*> g_frame_observer{nullptr};
}  // namespace

void set_frame_observer(FrameObserver* observer) { g_frame_observer.store(observer, std::memory_order_release); }

void FrameBuilder::begin(const std::array<std::uint8_t, 6>& destination, const std::array<std::uint8_t, 6>& source) {
  std::memcpy(buffer_.data(), destination.data(), 6);
  std::memcpy(buffer_.data() + 6, source.data(), 6);
  buffer_[12] = static_cast<std::uint8_t>(kEtherType >> 8);
  buffer_[13] = static_cast<std::uint8_t>(kEtherType & 0xFF);
  size_ = kEthernetHeaderBytes + kEcatHeaderBytes;
  count_ = 0;
  last_header_ = 0;
}

std::uint8_t* FrameBuilder::add(Command command, std::uint8_t index, std::uint32_t address, std::uint16_t length,
                                const std::uint8_t* data) {
  if (length > kMaxDatagramDataBytes || count_ == kMaxDatagrams) return nullptr;
  if (size_ + kDatagramOverheadBytes + length > kMaxFrameBytes) return nullptr;
  std::uint8_t* h = buffer_.data() + size_;
  if (count_ > 0) {  // the previous datagram now has a successor
    std::uint8_t* prev = buffer_.data() + last_header_;
    put_u16(prev + 6, static_cast<std::uint16_t>(get_u16(prev + 6) | 0x8000u));
  }
  h[0] = static_cast<std::uint8_t>(command);
  h[1] = index;
  put_u32(h + 2, address);
  put_u16(h + 6, length);
  put_u16(h + 8, 0);
  std::uint8_t* d = h + kDatagramHeaderBytes;
  if (data != nullptr) {
    std::memcpy(d, data, length);
  } else {
    std::memset(d, 0, length);
  }
  put_u16(d + length, 0);
  requests_[count_] = {command, index, address, length};
  last_header_ = size_;
  size_ += kDatagramOverheadBytes + length;
  ++count_;
  return d;
}

std::span<const std::uint8_t> FrameBuilder::finish() {
  const std::size_t list_length = size_ - kEthernetHeaderBytes - kEcatHeaderBytes;
  put_u16(buffer_.data() + kEthernetHeaderBytes, static_cast<std::uint16_t>((list_length & 0x07FFu) | 0x1000u));
  if (FrameObserver* observer = g_frame_observer.load(std::memory_order_acquire))
    observer->frame_finished({requests_.data(), count_});
  std::size_t total = size_;
  if (total < kMinFrameBytes) {
    std::memset(buffer_.data() + total, 0, kMinFrameBytes - total);
    total = kMinFrameBytes;
  }
  return {buffer_.data(), total};
}

}  // namespace rt::bus::ethercat
