#pragma once
/// @file
/// One emulated EtherCAT slave controller: register space + process RAM, SII, the AL state machine
/// with status codes, SyncManager checks, FMMU mapping and the working-counter rules.
///
/// Working-counter rules implemented (ETG.1000.4 §5.3):
/// - APRD/FPRD/BRD: +1 when the addressed slave reads (BRD ORs the register into the data);
/// - APWR/FPWR/BWR: +1 when written;
/// - APRW/FPRW/BRW: +3 (read +1, write +2);
/// - LRD: +1 if any FMMU read; LWR: +1 if any FMMU wrote; LRW: +1 read, +2 write;
/// - ARMW/FRMW: +1 for the addressed slave (reads) and +1 for every other slave (writes).
/// Position addressing: every slave increments ADP; the slave that sees ADP == 0 is addressed.
/// Process data: inputs (read FMMU) are served in SAFE-OP and OP; outputs (write FMMU) only in OP
/// (in SAFE-OP this slave's output SyncManager is disabled, so the write does not count).
/// Watchdog: in OP, no output write for `watchdog_s` -> SAFE-OP + error, code 0x001B.

#include <array>
#include <cstdint>
#include <vector>

#include "rt/bus/ethercat/config.hpp"
#include "rt/bus/ethercat/frame.hpp"
#include "rt/bus/ethercat/registers.hpp"

namespace rt::bus::ethercat {

class EmulatedEsc {
 public:
  EmulatedEsc(const SlaveConfig& config, double watchdog_s);

  /// Processes one datagram as it passes this slave (in place; updates ADP and WKC).
  void handle(Datagram& datagram);

  AlState state() const { return state_; }
  bool error() const { return error_; }
  std::uint16_t status_code() const { return status_code_; }
  std::uint16_t station_address() const { return get_u16(&memory_[reg::station_address]); }
  const SlaveConfig& config() const { return config_; }

  /// Output PDO bytes as last written by the master (meaningful while `outputs_valid()`).
  const std::uint8_t* outputs() const { return &memory_[config_.sm2_start]; }
  bool outputs_valid() const { return state_ == AlState::op && !error_; }
  /// The slave application updates its input PDO bytes (sensor values, drive status).
  std::uint8_t* inputs() { return &memory_[config_.sm3_start]; }

  /// Advances the slave's local time (watchdog).
  void advance_time(double dt_s);

  // --- fault injection (tests, virtual rig) ---
  /// Puts the slave into `state` with the error flag and `code`, as a local application error would.
  void inject_error(AlState state, std::uint16_t code);
  /// The slave's application restarts (e.g. a supply glitch on its logic): AL state INIT without
  /// error, SyncManagers and FMMUs cleared; the station address survives.
  void fall_back_to_init();
  /// A bypassed slave forwards frames without processing them (working counter comes up short).
  void set_bypassed(bool bypassed) { bypassed_ = bypassed; }
  bool bypassed() const { return bypassed_; }

  /// Direct register access for tests.
  std::uint8_t* memory() { return memory_.data(); }

 private:
  void read_register(std::uint16_t ado, std::uint8_t* data, std::uint16_t length, bool or_into) const;
  void write_register(std::uint16_t ado, const std::uint8_t* data, std::uint16_t length);
  bool logical(Datagram& d, bool allow_read, bool allow_write, bool& wrote);
  void on_al_control(std::uint16_t value);
  void on_sii_control();
  void set_state(AlState state, bool error, std::uint16_t code);
  std::uint16_t check_sync_managers() const;

  SlaveConfig config_;
  double watchdog_s_;
  std::vector<std::uint16_t> sii_;
  std::array<std::uint8_t, reg::memory_bytes> memory_{};
  AlState state_ = AlState::init;
  bool error_ = false;
  std::uint16_t status_code_ = 0;
  bool bypassed_ = false;
  double since_output_write_s_ = 0.0;
};

}  // namespace rt::bus::ethercat
