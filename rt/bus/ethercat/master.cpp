#include "rt/bus/ethercat/master.hpp"

#include <cstdio>
#include <cstring>
#include <thread>

#include "rt/bus/ethercat/sii.hpp"

namespace rt::bus::ethercat {
namespace {
std::string hex32(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08X", v);
  return buf;
}
std::string hex16(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%04X", v);
  return buf;
}

void put_sm(std::uint8_t* p, std::uint16_t start, std::uint16_t length, std::uint8_t control, bool enable) {
  put_u16(p, start);
  put_u16(p + 2, length);
  p[4] = control;
  p[5] = 0;
  p[6] = enable ? 1 : 0;
  p[7] = 0;
}
void put_fmmu(std::uint8_t* p, std::uint32_t logical, std::uint16_t length, std::uint16_t physical, std::uint8_t type) {
  put_u32(p, logical);
  put_u16(p + 4, length);
  p[6] = 0;     // logical start bit
  p[7] = 7;     // logical end bit
  put_u16(p + 8, physical);
  p[10] = 0;    // physical start bit
  p[11] = type;
  p[12] = 1;    // activate
}
}  // namespace

SlaveMapping slave_mapping(const SlaveConfig& slave, std::uint32_t logical_base) {
  SlaveMapping m;
  const LogicalLayout layout = logical_layout(slave.role);
  if (slave.output_bytes > 0) {
    put_sm(m.sync_managers.data(), slave.sm2_start, slave.output_bytes, kSmControlOutputs, true);
    put_fmmu(m.fmmus.data(), logical_base + layout.output_offset, slave.output_bytes, slave.sm2_start, kFmmuWrite);
  }
  put_sm(m.sync_managers.data() + 8, slave.sm3_start, slave.input_bytes, kSmControlInputs, true);
  put_fmmu(m.fmmus.data() + 16, logical_base + layout.input_offset, slave.input_bytes, slave.sm3_start, kFmmuRead);
  return m;
}

Master::Master(Link& link, const EthercatConfig& config) : link_(link), config_(config) {}

bool Master::transact(FrameBuilder& builder, std::uint8_t index, int retries) {
  const std::span<const std::uint8_t> frame = builder.finish();
  for (int attempt = 0; attempt <= retries; ++attempt) {
    ++frames_;
    if (link_.send(frame) != SendResult::ok) return false;
    const std::int64_t deadline = monotonic_ns() + static_cast<std::int64_t>(config_.frame_timeout_us) * 1000;
    for (;;) {
      const int n = link_.receive(rx_, deadline);
      if (n <= 0) break;
      if (FrameParser::parse(std::span<std::uint8_t>(rx_.data(), static_cast<std::size_t>(n)), reply_) != ParseError::ok) continue;
      if (reply_.datagrams[0].index == index) return true;  // stale replies of earlier frames are skipped
    }
  }
  return false;
}

int Master::exchange_one(Command command, std::uint16_t adp, std::uint16_t ado, std::uint8_t* data, std::uint16_t length) {
  const std::uint8_t index = next_index();
  builder_.begin(kBroadcastMac, link_.mac());
  builder_.add(command, index, adp, ado, length, data);
  if (!transact(builder_, index)) return -1;
  const Datagram& d = reply_.datagrams[0];
  if (d.length != length) return -1;
  std::memcpy(data, d.data, length);
  return d.wkc();
}

bool Master::fail(BringUpResult& result, int slave, std::string message, std::uint16_t code) {
  result.ok = false;
  result.slave = slave;
  result.al_status_code = code;
  result.error = std::move(message);
  return false;
}

bool Master::read_sii(std::uint16_t station, std::uint16_t word, std::array<std::uint8_t, 8>& data) {
  std::uint8_t command[6];
  put_u16(command, reg::sii_read_command);
  put_u16(command + 2, word);
  put_u16(command + 4, 0);
  if (exchange_one(Command::fpwr, station, reg::sii_control, command, sizeof command) != 1) return false;
  const std::int64_t deadline = monotonic_ns() + static_cast<std::int64_t>(config_.bring_up_timeout_ms) * 1000000;
  for (;;) {
    std::uint8_t status[2] = {0, 0};
    if (exchange_one(Command::fprd, station, reg::sii_control, status, 2) != 1) return false;
    const std::uint16_t s = get_u16(status);
    if ((s & reg::sii_error_command) != 0) return false;
    if ((s & reg::sii_busy) == 0) break;
    if (monotonic_ns() > deadline) return false;
  }
  data.fill(0);
  return exchange_one(Command::fprd, station, reg::sii_data, data.data(), 8) == 1;
}

bool Master::request_state(BringUpResult& result, AlState target) {
  const std::size_t n = config_.slaves.size();
  for (std::size_t p = 0; p < n; ++p) {
    std::uint8_t control[2];
    put_u16(control, static_cast<std::uint16_t>(target));
    const auto station = static_cast<std::uint16_t>(kFirstStationAddress + p);
    if (exchange_one(Command::fpwr, station, reg::al_control, control, 2) != 1) {
      return fail(result, static_cast<int>(p), "slave " + std::to_string(p) + " (" + config_.slaves[p].name +
                                                   "): no answer to the AL control write for " + to_string(target));
    }
  }
  const std::int64_t deadline = monotonic_ns() + static_cast<std::int64_t>(config_.bring_up_timeout_ms) * 1000000;
  for (;;) {
    bool all = true;
    for (std::size_t p = 0; p < n; ++p) {
      std::uint8_t status[6] = {};
      const auto station = static_cast<std::uint16_t>(kFirstStationAddress + p);
      if (exchange_one(Command::fprd, station, reg::al_status, status, 6) != 1) {
        return fail(result, static_cast<int>(p), "slave " + std::to_string(p) + " (" + config_.slaves[p].name +
                                                     "): no answer to the AL status read");
      }
      const std::uint16_t s = get_u16(status);
      const std::uint16_t code = get_u16(status + 4);
      if (s & kAlErrorFlag) {
        return fail(result, static_cast<int>(p),
                    "slave " + std::to_string(p) + " (" + config_.slaves[p].name + ") refused " + to_string(target) +
                        ": AL status " + hex16(s) + ", AL status code " + hex16(code) + " (" +
                        al_status_code_text(code) + ")",
                    code);
      }
      if ((s & 0x0F) != static_cast<std::uint16_t>(target)) all = false;
    }
    if (all) return true;
    if (monotonic_ns() > deadline) {
      return fail(result, -1, std::string("timeout waiting for ") + to_string(target));
    }
    std::this_thread::yield();
  }
}

BringUpResult Master::bring_up() {
  BringUpResult result;
  const std::int64_t start = monotonic_ns();
  const std::uint64_t frames_at_start = frames_;
  const auto finish = [&](bool ok) {
    result.ok = ok;
    result.frames = frames_ - frames_at_start;
    result.seconds_to_op = static_cast<double>(monotonic_ns() - start) * 1e-9;
    return result;
  };
  if (!link_.is_up()) {
    fail(result, -1, "link is down");
    return finish(false);
  }
  // 1. Count the slaves: every slave increments the WKC of a broadcast read.
  std::uint8_t type[2] = {};
  const int count = exchange_one(Command::brd, 0, reg::type, type, 2);
  if (count < 0) {
    fail(result, -1, "no reply to the slave-count BRD (nothing connected?)");
    return finish(false);
  }
  result.slaves_found = static_cast<std::size_t>(count);
  if (static_cast<std::size_t>(count) != config_.slaves.size()) {
    fail(result, -1, "found " + std::to_string(count) + " slaves, config/ethercat.json lists " +
                         std::to_string(config_.slaves.size()));
    return finish(false);
  }
  // Reset: every slave to INIT (acknowledging any error), FMMUs and SyncManagers cleared.
  std::uint8_t init[2];
  put_u16(init, static_cast<std::uint16_t>(static_cast<std::uint16_t>(AlState::init) | kAlErrorFlag));
  std::array<std::uint8_t, 64> zeros{};
  const struct {
    std::uint16_t address;
    std::uint8_t* data;
    std::uint16_t length;
    const char* what;
  } resets[] = {{reg::al_control, init, 2, "AL control INIT+ACK"},
                {reg::fmmu_base, zeros.data(), 48, "FMMU reset"},
                {reg::sm_base, zeros.data(), 32, "SyncManager reset"}};
  for (const auto& r : resets) {
    const int wkc = exchange_one(Command::bwr, 0, r.address, r.data, r.length);
    if (wkc != count) {
      fail(result, -1, std::string(r.what) + " broadcast: " +
                           (wkc < 0 ? std::string("no reply") : "working counter " + std::to_string(wkc) + " of " + std::to_string(count)));
      return finish(false);
    }
  }
  // 2. Station addresses by auto-increment position (ADP = -p).
  for (std::size_t p = 0; p < config_.slaves.size(); ++p) {
    std::uint8_t address[2];
    put_u16(address, static_cast<std::uint16_t>(kFirstStationAddress + p));
    const auto adp = static_cast<std::uint16_t>(0x10000 - p);
    if (exchange_one(Command::apwr, adp, reg::station_address, address, 2) != 1) {
      fail(result, static_cast<int>(p), "slave " + std::to_string(p) + ": station address write not acknowledged");
      return finish(false);
    }
  }
  // 3. Identity and SyncManager layout from SII.
  for (std::size_t p = 0; p < config_.slaves.size(); ++p) {
    const SlaveConfig& want = config_.slaves[p];
    const auto station = static_cast<std::uint16_t>(kFirstStationAddress + p);
    std::array<std::uint8_t, 8> a{};
    std::array<std::uint8_t, 8> b{};
    if (!read_sii(station, sii::word_vendor, a) || !read_sii(station, sii::word_revision, b)) {
      fail(result, static_cast<int>(p), "slave " + std::to_string(p) + " (" + want.name + "): SII read failed");
      return finish(false);
    }
    const std::uint32_t vendor = get_u32(a.data());
    const std::uint32_t product = get_u32(a.data() + 4);
    const std::uint32_t revision = get_u32(b.data());
    const std::string who = "slave " + std::to_string(p) + " (" + want.name + ")";
    if (vendor != want.vendor_id) {
      fail(result, static_cast<int>(p), who + ": SII vendor_id " + hex32(vendor) + ", config expects " + hex32(want.vendor_id));
      return finish(false);
    }
    if (product != want.product_code) {
      fail(result, static_cast<int>(p), who + ": SII product_code " + hex32(product) + ", config expects " + hex32(want.product_code));
      return finish(false);
    }
    if (revision != want.revision) {
      fail(result, static_cast<int>(p), who + ": SII revision " + hex32(revision) + ", config expects " + hex32(want.revision));
      return finish(false);
    }
    // Walk the categories to the SyncManager one and compare its SM2/SM3 lengths with the config.
    std::uint16_t word = sii::word_first_category;
    bool sm_checked = false;
    for (int guard = 0; guard < 64 && !sm_checked; ++guard) {
      if (!read_sii(station, word, a)) {
        fail(result, static_cast<int>(p), who + ": SII read of category header at word " + hex16(word) + " failed");
        return finish(false);
      }
      const std::uint16_t category = get_u16(a.data());
      const std::uint16_t size_words = get_u16(a.data() + 2);
      if (category == sii::category_end) break;
      if (category == sii::category_sync_manager && size_words >= 16) {
        std::array<std::uint8_t, 8> sm2{};
        std::array<std::uint8_t, 8> sm3{};
        if (!read_sii(station, static_cast<std::uint16_t>(word + 2 + 8), sm2) ||
            !read_sii(station, static_cast<std::uint16_t>(word + 2 + 12), sm3)) {
          fail(result, static_cast<int>(p), who + ": SII read of the SyncManager category failed");
          return finish(false);
        }
        const std::uint16_t out_len = get_u16(sm2.data() + 2);
        const std::uint16_t in_len = get_u16(sm3.data() + 2);
        if (out_len != want.output_bytes || in_len != want.input_bytes) {
          fail(result, static_cast<int>(p), who + ": SII SyncManagers carry " + std::to_string(out_len) + " B out / " +
                                                std::to_string(in_len) + " B in, config expects " +
                                                std::to_string(want.output_bytes) + " / " + std::to_string(want.input_bytes));
          return finish(false);
        }
        sm_checked = true;
      }
      word = static_cast<std::uint16_t>(word + 2 + size_words);
    }
    if (!sm_checked) {
      fail(result, static_cast<int>(p), who + ": SII has no readable SyncManager category");
      return finish(false);
    }
  }
  // 4-5. PRE-OP, then SyncManagers and FMMUs, then SAFE-OP and OP.
  if (!request_state(result, AlState::pre_op)) return finish(false);
  for (std::size_t p = 0; p < config_.slaves.size(); ++p) {
    SlaveMapping m = slave_mapping(config_.slaves[p], config_.logical_base);
    const auto station = static_cast<std::uint16_t>(kFirstStationAddress + p);
    if (exchange_one(Command::fpwr, station, static_cast<std::uint16_t>(reg::sm_base + 16), m.sync_managers.data(), 16) != 1 ||
        exchange_one(Command::fpwr, station, reg::fmmu_base, m.fmmus.data(), 32) != 1) {
      fail(result, static_cast<int>(p), "slave " + std::to_string(p) + " (" + config_.slaves[p].name + "): SM/FMMU write not acknowledged");
      return finish(false);
    }
  }
  if (!request_state(result, AlState::safe_op)) return finish(false);
  if (!request_state(result, AlState::op)) return finish(false);
  return finish(true);
}

}  // namespace rt::bus::ethercat
