// The EtherCAT wire format checked by a decoder that is not ours. The master's own tests run
// against the project's emulated slaves, which parse frames with the same codec the master builds
// them with, so a mistake made symmetrically in both (a field at the wrong offset, a wrong bit)
// cannot show there. Here Wireshark's EtherCAT dissector (Debian's tshark) reads the frames.
//
// This test process enters a network namespace of its own, makes a veth pair, runs
// ecat-virtual-rig (bench backend) on the slaves' end and two tcpdumps (what reaches the slaves'
// end, what comes back to the master's end), then runs the master in-process on the master's end:
// bring-up to OP and 1 s of the cyclic exchange at the configured period. A FrameObserver records every frame the
// master finished, as the datagrams it asked the builder for. Then, from tshark's decode:
// - zero malformed packets and zero expert infos in either direction;
// - the master's frames on the wire are exactly the recorded ones, in order (a retransmission of
//   an unanswered acyclic frame repeats it): command, index, address, length, "more" bits, the
//   EtherCAT header's length and type, working counter 0 as sent;
// - every reply answers one of them, with the address a slave gives back (position-addressed and
//   broadcast ADP advanced by one per slave) and the working counter ETG.1000.4 defines for the
//   six slaves of config/ethercat.json, which for the cyclic LRW and BRD must also be what the
//   master expects (`expected_lrw_wkc`, the slave count).
#include <gtest/gtest.h>

#include <time.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "config/loader/ethercat_config.hpp"
#include "rt/bus/ethercat/ethercat_bus.hpp"
#include "rt/bus/ethercat/frame.hpp"
#include "rt/bus/ethercat/raw_socket_link.hpp"
#include "tests/support/child_process.hpp"
#include "tests/support/network_namespace.hpp"
#include "tests/support/skip_or_fail.hpp"

namespace fs = std::filesystem;
using namespace rt::bus;
using namespace rt::bus::ethercat;
using test_support::Child;
using test_support::read_text_file;

namespace {

/// Every frame the master finishes, as asked for; storage reserved up front so that recording in
/// the cycle does not allocate.
class IntentRecorder final : public FrameObserver {
 public:
  IntentRecorder() {
    datagrams_.reserve(1 << 20);
    frame_ends_.reserve(1 << 18);
  }
  void frame_finished(std::span<const DatagramRequest> datagrams) override {
    if (datagrams_.size() + datagrams.size() > datagrams_.capacity() || frame_ends_.size() == frame_ends_.capacity()) {
      overflowed_ = true;
      return;
    }
    datagrams_.insert(datagrams_.end(), datagrams.begin(), datagrams.end());
    frame_ends_.push_back(datagrams_.size());
  }
  std::vector<std::vector<DatagramRequest>> frames() const {
    std::vector<std::vector<DatagramRequest>> out;
    std::size_t begin = 0;
    for (const std::size_t end : frame_ends_) {
      out.emplace_back(datagrams_.begin() + static_cast<std::ptrdiff_t>(begin), datagrams_.begin() + static_cast<std::ptrdiff_t>(end));
      begin = end;
    }
    return out;
  }
  bool overflowed() const { return overflowed_; }

 private:
  std::vector<DatagramRequest> datagrams_;
  std::vector<std::size_t> frame_ends_;
  bool overflowed_ = false;
};

/// One datagram as tshark decoded it.
struct WireDatagram {
  unsigned command = 0, index = 0, length = 0, working_counter = 0;
  std::uint32_t address = 0;  // ADP | ADO << 16, or the logical address
  bool circulating = false, more = false;
};
struct WireFrame {
  unsigned number = 0, ecat_length = 0, ecat_type = 0;
  std::vector<WireDatagram> datagrams;
  bool malformed = false;
  std::string expert;
};

const char* const kFields[] = {"frame.number", "ecatf.length", "ecatf.type", "ecat.cmd", "ecat.idx", "ecat.adp",
                               "ecat.ado", "ecat.lad", "ecat.subframe.length", "ecat.subframe.circulating",
                               "ecat.subframe.more", "ecat.cnt", "_ws.malformed", "_ws.expert.message"};
constexpr std::size_t kFieldCount = sizeof(kFields) / sizeof(kFields[0]);

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, separator)) parts.push_back(part);
  if (!text.empty() && text.back() == separator) parts.emplace_back();
  return parts;
}
std::vector<unsigned long> numbers(const std::string& list) {
  std::vector<unsigned long> out;
  for (const auto& v : split(list, ',')) {
    if (v == "True") out.push_back(1);
    else if (v == "False") out.push_back(0);
    else out.push_back(std::stoul(v, nullptr, 0));
  }
  return out;
}
bool is_logical(unsigned command) {
  return command == static_cast<unsigned>(Command::lrd) || command == static_cast<unsigned>(Command::lwr) ||
         command == static_cast<unsigned>(Command::lrw);
}

/// tshark's decode of `pcap`, one WireFrame per packet; `error` says what went wrong.
std::vector<WireFrame> decode(const fs::path& pcap, const fs::path& dir, std::string& error) {
  std::string command = "tshark -n -r '" + pcap.string() + "' -T fields -E separator=';' -E occurrence=a -E aggregator=','";
  for (const char* f : kFields) command += std::string(" -e ") + f;
  const fs::path out = dir / (pcap.stem().string() + ".tshark.txt");
  const fs::path err = dir / (pcap.stem().string() + ".tshark.err");
  if (std::system((command + " > '" + out.string() + "' 2> '" + err.string() + "'").c_str()) != 0) {
    error = "tshark failed: " + read_text_file(err);
    return {};
  }
  std::vector<WireFrame> frames;
  std::istringstream lines(read_text_file(out));
  for (std::string line; std::getline(lines, line);) {
    const auto f = split(line, ';');
    if (f.size() != kFieldCount) {
      error = "unexpected tshark line: " + line;
      return {};
    }
    WireFrame w;
    w.number = static_cast<unsigned>(std::stoul(f[0]));
    w.ecat_length = f[1].empty() ? 0 : static_cast<unsigned>(std::stoul(f[1], nullptr, 0));
    w.ecat_type = f[2].empty() ? 0 : static_cast<unsigned>(std::stoul(f[2], nullptr, 0));
    const auto cmd = numbers(f[3]), idx = numbers(f[4]), adp = numbers(f[5]), ado = numbers(f[6]), lad = numbers(f[7]),
               len = numbers(f[8]), circ = numbers(f[9]), more = numbers(f[10]), cnt = numbers(f[11]);
    std::size_t physical = 0, logical = 0;
    for (std::size_t k = 0; k < cmd.size(); ++k) {
      WireDatagram d;
      d.command = static_cast<unsigned>(cmd[k]);
      d.index = k < idx.size() ? static_cast<unsigned>(idx[k]) : 0xFFFF;
      if (is_logical(d.command)) {
        d.address = logical < lad.size() ? static_cast<std::uint32_t>(lad[logical]) : 0xFFFFFFFF;
        ++logical;
      } else {
        d.address = physical < adp.size() && physical < ado.size()
                        ? static_cast<std::uint32_t>(adp[physical] | (ado[physical] << 16)) : 0xFFFFFFFF;
        ++physical;
      }
      d.length = k < len.size() ? static_cast<unsigned>(len[k]) : 0xFFFF;
      d.circulating = k < circ.size() && circ[k] != 0;
      d.more = k < more.size() && more[k] != 0;
      d.working_counter = k < cnt.size() ? static_cast<unsigned>(cnt[k]) : 0xFFFF;
      w.datagrams.push_back(d);
    }
    w.malformed = !f[12].empty();
    w.expert = f[13];
    frames.push_back(std::move(w));
  }
  return frames;
}

std::string describe(const std::vector<WireDatagram>& datagrams) {
  std::string s;
  char buffer[96];
  for (const auto& d : datagrams) {
    std::snprintf(buffer, sizeof buffer, " [%s idx 0x%02x addr 0x%08x len %u wkc %u]",
                  to_string(static_cast<Command>(d.command)), d.index, d.address, d.length, d.working_counter);
    s += buffer;
  }
  return s;
}
std::string describe(const std::vector<DatagramRequest>& requests) {
  std::string s;
  char buffer[96];
  for (const auto& r : requests) {
    std::snprintf(buffer, sizeof buffer, " [%s idx 0x%02x addr 0x%08x len %u]", to_string(r.command), r.index, r.address,
                  static_cast<unsigned>(r.length));
    s += buffer;
  }
  return s;
}

/// Whether the master's frame on the wire is `intended`, header and datagram for datagram.
bool sent_as_intended(const WireFrame& w, const std::vector<DatagramRequest>& intended) {
  if (w.datagrams.size() != intended.size() || w.ecat_type != 1) return false;
  unsigned list_length = 0;
  for (std::size_t k = 0; k < intended.size(); ++k) {
    const WireDatagram& d = w.datagrams[k];
    const DatagramRequest& r = intended[k];
    if (d.command != static_cast<unsigned>(r.command) || d.index != r.index || d.address != r.address ||
        d.length != r.length || d.working_counter != 0 || d.circulating || d.more != (k + 1 < intended.size()))
      return false;
    list_length += static_cast<unsigned>(kDatagramOverheadBytes) + d.length;
  }
  return w.ecat_length == list_length;
}

bool advances_adp(unsigned command) {
  switch (static_cast<Command>(command)) {
    case Command::aprd: case Command::apwr: case Command::aprw: case Command::armw:
    case Command::brd: case Command::bwr: case Command::brw:
      return true;
    default:
      return false;
  }
}

/// The six slaves of config/ethercat.json as a reply's working counter sees them.
struct Segment {
  unsigned slaves = 0, readers = 0, writers = 0;  // slaves with inputs (FMMU read) / outputs (FMMU write)
  std::uint32_t logical_base = 0, image_bytes = 0;
};

/// ETG.1000.4's working counter for `d` answered by `segment` in OP: +1 per slave that reads or
/// writes what is addressed to it, +3 for a read-write; NOP none.
unsigned etg_working_counter(const WireDatagram& d, const Segment& segment) {
  const auto adp = static_cast<std::uint16_t>(d.address & 0xFFFF);
  // A reply carries the ADP every slave advanced; the slave hit is the one the request named.
  const auto request_adp = static_cast<std::uint16_t>(adp - segment.slaves);
  const bool position_hit = static_cast<std::uint16_t>(0 - request_adp) < segment.slaves;
  const bool station_hit = adp >= kFirstStationAddress && adp < kFirstStationAddress + segment.slaves;
  const bool whole_image = d.address == segment.logical_base && d.length == segment.image_bytes;
  switch (static_cast<Command>(d.command)) {
    case Command::nop: return 0;
    case Command::aprd: case Command::apwr: return position_hit ? 1 : 0;
    case Command::aprw: return position_hit ? 3 : 0;
    case Command::fprd: case Command::fpwr: return station_hit ? 1 : 0;
    case Command::fprw: return station_hit ? 3 : 0;
    case Command::brd: case Command::bwr: return segment.slaves;
    case Command::brw: return 3 * segment.slaves;
    case Command::lrd: return whole_image ? segment.readers : 0xFFFF;
    case Command::lwr: return whole_image ? segment.writers : 0xFFFF;
    case Command::lrw: return whole_image ? segment.readers + 2 * segment.writers : 0xFFFF;
    default: return 0xFFFF;  // ARMW/FRMW: the master sends none
  }
}

using DatagramKey = std::tuple<unsigned, unsigned, std::uint32_t, unsigned>;  // command, index, address, length
std::vector<DatagramKey> key_of(const std::vector<DatagramRequest>& frame) {
  std::vector<DatagramKey> k;
  for (const auto& r : frame) k.emplace_back(static_cast<unsigned>(r.command), r.index, r.address, r.length);
  return k;
}

/// tcpdump's own count of packets the kernel dropped before it could read them ("" if not reported).
std::string kernel_drops(const std::string& tcpdump_stderr) {
  const auto at = tcpdump_stderr.find(" packets dropped by kernel");
  if (at == std::string::npos) return "";
  const auto begin = tcpdump_stderr.rfind('\n', at);
  return tcpdump_stderr.substr(begin == std::string::npos ? 0 : begin + 1, at - (begin == std::string::npos ? 0 : begin + 1));
}

bool wait_for_text(const fs::path& file, const std::string& text, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (read_text_file(file).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

}  // namespace

TEST(EthercatWireFormat, BringUpAndOneSecondOfCyclesDecodeCleanlyAsTheMasterIntended) {
  if (std::system("command -v tshark > /dev/null && command -v tcpdump > /dev/null") != 0)
    BC_SKIP_OR_FAIL("tshark and tcpdump are needed (scripts/install-deps.sh installs them)");
  const std::string why = test_support::enter_private_network_namespace();
  if (!why.empty()) BC_SKIP_OR_FAIL("no private network namespace available: " + why);
  ASSERT_EQ(std::system("ip link set lo up && ip link add ecm type veth peer name ecs && "
                        "ip link set ecm up && ip link set ecs up"), 0) << "could not make the veth pair";
  const fs::path dir = fs::temp_directory_path() / ("ecat_wire_" + std::to_string(::getpid()));
  fs::create_directories(dir);

  // What the master sent, as it arrives at the slaves' end (the master's socket bypasses the
  // qdisc, and with it the capture taps of its own end), and what comes back to the master's end:
  // separate captures (-Q in), EtherCAT only.
  Child sent_capture, reply_capture, rig;
  auto capture_argv = [&](const char* interface, const fs::path& file) {
    return std::vector<std::string>{"tcpdump", "-i", interface, "-n", "-s", "2048", "-B", "32768", "-U", "-Z", "root",
                                    "--immediate-mode", "-Q", "in", "-w", file.string(), "ether proto 0x88a4"};
  };
  sent_capture.spawn(capture_argv("ecs", dir / "sent.pcap"), dir / "sent.out", dir / "sent.err");
  reply_capture.spawn(capture_argv("ecm", dir / "replies.pcap"), dir / "replies.out", dir / "replies.err");
  ASSERT_TRUE(wait_for_text(dir / "sent.err", "listening on", std::chrono::seconds(20))) << read_text_file(dir / "sent.err");
  ASSERT_TRUE(wait_for_text(dir / "replies.err", "listening on", std::chrono::seconds(20))) << read_text_file(dir / "replies.err");
  // Lockstep: the slaves' watchdogs count process-data frames, not wall time, so a master this
  // loaded machine pauses for more than 100 ms does not take them out of OP mid-capture (the frames
  // are checked here, not the segment's timing).
  rig.spawn({ECAT_RIG_BIN, "--interface", "ecs", "--config", ECAT_CONFIG_FILE, "--backend", "bench", "--lockstep"},
            dir / "rig.out",
            dir / "rig.err");
  ASSERT_GT(rig.pid, 0);

  EthercatConfig config = cfg::load_ethercat_config(ECAT_CONFIG_FILE);
  IntentRecorder intent;
  std::uint16_t expected_lrw_wkc = 0;
  std::size_t slaves_found = 0;
  std::uint64_t cycles = 0;
  {
    RawSocketLink link("ecm", false);
    EthercatBus bus(link, config);
    set_frame_observer(&intent);
    const BringUpResult up = bus.start();
    ASSERT_TRUE(up.ok) << up.error << "\nrig: " << read_text_file(dir / "rig.err");
    slaves_found = up.slaves_found;
    expected_lrw_wkc = bus.expected_lrw_wkc();
    // 1 s of the cyclic exchange on an absolute schedule; a cycle this loaded machine misses is
    // skipped (frames are checked, not their timing).
    const std::int64_t period_ns = static_cast<std::int64_t>(config.cycle_us) * 1000;
    std::int64_t next = monotonic_ns() + period_ns;
    const std::int64_t end = next + 1'000'000'000;
    ProcessOutputs outputs{};
    ProcessInputs inputs{};
    while (next < end) {
      const timespec ts{static_cast<time_t>(next / 1'000'000'000), static_cast<long>(next % 1'000'000'000)};
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
      }
      bus.exchange(outputs, inputs);
      ++cycles;
      next += period_ns;
      while (next < monotonic_ns()) next += period_ns;
    }
    set_frame_observer(nullptr);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the last reply comes back
  }
  EXPECT_EQ(sent_capture.stop(std::chrono::seconds(20), SIGINT), 0) << read_text_file(dir / "sent.err");
  EXPECT_EQ(reply_capture.stop(std::chrono::seconds(20), SIGINT), 0) << read_text_file(dir / "replies.err");
  rig.stop();
  ASSERT_FALSE(intent.overflowed());
  // A capture that lost packets cannot be compared frame for frame.
  ASSERT_EQ(kernel_drops(read_text_file(dir / "sent.err")), "0") << read_text_file(dir / "sent.err");
  ASSERT_EQ(kernel_drops(read_text_file(dir / "replies.err")), "0") << read_text_file(dir / "replies.err");

  std::string error;
  const std::vector<WireFrame> sent = decode(dir / "sent.pcap", dir, error);
  ASSERT_TRUE(error.empty()) << error;
  const std::vector<WireFrame> replies = decode(dir / "replies.pcap", dir, error);
  ASSERT_TRUE(error.empty()) << error;
  const std::vector<std::vector<DatagramRequest>> intended = intent.frames();
  std::printf("master: %zu frames finished (%llu cycles after bring-up); wire: %zu sent, %zu replies\n",
              intended.size(), static_cast<unsigned long long>(cycles), sent.size(), replies.size());
  ASSERT_GT(intended.size(), cycles);

  // Zero malformed packets and zero expert infos, both ways.
  for (const auto* capture : {&sent, &replies})
    for (const WireFrame& w : *capture) {
      EXPECT_FALSE(w.malformed) << "frame " << w.number << " malformed:" << describe(w.datagrams);
      EXPECT_TRUE(w.expert.empty()) << "frame " << w.number << " expert info: " << w.expert;
    }

  // The master's frames on the wire are the intended ones in order; an acyclic frame left
  // unanswered is sent again as it was.
  std::size_t next_intended = 0, retransmissions = 0, mismatches = 0;
  for (const WireFrame& w : sent) {
    if (next_intended < intended.size() && sent_as_intended(w, intended[next_intended])) {
      ++next_intended;
    } else if (next_intended > 0 && sent_as_intended(w, intended[next_intended - 1])) {
      ++retransmissions;
    } else if (++mismatches <= 5) {
      ADD_FAILURE() << "wire frame " << w.number << ":" << describe(w.datagrams) << "\n  intended:"
                    << (next_intended < intended.size() ? describe(intended[next_intended]) : std::string(" nothing"));
    }
  }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_EQ(next_intended, intended.size()) << "intended frames not seen on the wire";
  std::printf("sent as intended: %zu frames, %zu retransmissions\n", next_intended, retransmissions);

  // Replies: each answers an intended frame; ADP and working counters as ETG.1000.4 defines them.
  const nlohmann::json doc = nlohmann::json::parse(read_text_file(ECAT_CONFIG_FILE));
  Segment segment;
  segment.logical_base = config.logical_base;
  for (const auto& s : doc.at("slaves")) {
    ++segment.slaves;
    segment.readers += s.at("input_bytes").get<unsigned>() > 0 ? 1 : 0;
    segment.writers += s.at("output_bytes").get<unsigned>() > 0 ? 1 : 0;
    segment.image_bytes += s.at("input_bytes").get<unsigned>() + s.at("output_bytes").get<unsigned>();
  }
  EXPECT_EQ(slaves_found, segment.slaves);
  EXPECT_EQ(expected_lrw_wkc, segment.readers + 2 * segment.writers) << "the master's expected LRW working counter";
  std::map<std::vector<DatagramKey>, int> intended_keys;
  for (const auto& frame : intended) ++intended_keys[key_of(frame)];
  std::size_t unmatched = 0, wrong_counters = 0, cyclic_replies = 0;
  for (const WireFrame& w : replies) {
    std::vector<DatagramRequest> asked;
    for (const WireDatagram& d : w.datagrams) {
      const std::uint32_t adp = d.address & 0xFFFF;
      const std::uint32_t request_adp = advances_adp(d.command) ? ((adp - segment.slaves) & 0xFFFF) : adp;
      asked.push_back({static_cast<Command>(d.command), static_cast<std::uint8_t>(d.index),
                       (d.address & 0xFFFF0000u) | request_adp, static_cast<std::uint16_t>(d.length)});
    }
    if (!intended_keys.contains(key_of(asked))) {
      if (++unmatched <= 5) ADD_FAILURE() << "reply frame " << w.number << " answers no intended frame:" << describe(w.datagrams);
      continue;
    }
    bool lrw = false;
    for (std::size_t k = 0; k < w.datagrams.size(); ++k) {
      const WireDatagram& d = w.datagrams[k];
      lrw = lrw || d.command == static_cast<unsigned>(Command::lrw);
      const unsigned want = etg_working_counter(d, segment);
      const bool ok = d.working_counter == want && !d.circulating && d.more == (k + 1 < w.datagrams.size());
      if (!ok && ++wrong_counters <= 5)
        ADD_FAILURE() << "reply frame " << w.number << " datagram " << k << ": working counter " << d.working_counter
                      << ", ETG.1000.4 gives " << want << ":" << describe(w.datagrams);
    }
    cyclic_replies += lrw ? 1 : 0;
  }
  EXPECT_EQ(unmatched, 0u);
  EXPECT_EQ(wrong_counters, 0u);
  EXPECT_GT(cyclic_replies, 0u) << "no cyclic frame came back";
  std::printf("replies: %zu (%zu cyclic), all answering intended frames with ETG working counters\n", replies.size(),
              cyclic_replies);
  fs::remove_all(dir);
}
