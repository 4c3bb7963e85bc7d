#pragma once
/// @file
/// Master bring-up (acyclic, not real-time): count slaves with BRD, assign station addresses with
/// APWR, check each slave's SII identity and SyncManager layout against the configuration, write
/// SyncManagers and FMMUs for the fixed PDO layout, then walk INIT -> PRE-OP -> SAFE-OP -> OP,
/// reporting the AL status code of a slave that refuses a transition.
///
/// Station address of the slave at position p: 0x1001 + p. Logical image: the bytes of
/// ProcessOutputs followed by ProcessInputs at `logical_base`; each slave has FMMU0 (outputs,
/// write) and FMMU1 (inputs, read) onto SM2 / SM3.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "rt/bus/ethercat/config.hpp"
#include "rt/bus/ethercat/frame.hpp"
#include "rt/bus/ethercat/link.hpp"
#include "rt/bus/ethercat/registers.hpp"

namespace rt::bus::ethercat {

inline constexpr std::uint16_t kFirstStationAddress = 0x1001;

/// Outcome of `Master::bring_up`.
struct BringUpResult {
  bool ok = false;
  std::string error;                 ///< empty when ok; otherwise names the step, slave and values
  int slave = -1;                    ///< wire position of the failing slave, -1 if not slave-specific
  std::uint16_t al_status_code = 0;  ///< AL status code reported by the failing slave
  std::size_t slaves_found = 0;
  double seconds_to_op = 0.0;        ///< wall time from the first frame to all slaves in OP
  std::uint64_t frames = 0;          ///< frames exchanged during bring-up
};

/// SM2/SM3 register contents (16 B at 0x0810) and FMMU0/FMMU1 (32 B at 0x0600) for one slave.
struct SlaveMapping {
  std::array<std::uint8_t, 16> sync_managers{};
  std::array<std::uint8_t, 32> fmmus{};
};
/// The mapping the master writes for `slave` (pure function of the configuration).
SlaveMapping slave_mapping(const SlaveConfig& slave, std::uint32_t logical_base);

class Master {
 public:
  Master(Link& link, const EthercatConfig& config);

  /// Runs the whole bring-up; blocks for at most a few bring_up_timeout_ms.
  BringUpResult bring_up();

  /// One acyclic frame: sends what `builder` holds, waits for the reply with the same index
  /// (retrying `retries` times on loss). Returns false when no reply came. The reply is in `reply()`.
  bool transact(FrameBuilder& builder, std::uint8_t index, int retries = 10);
  const ParsedFrame& reply() const { return reply_; }
  std::uint8_t next_index() { return index_++; }
  Link& link() { return link_; }
  const EthercatConfig& config() const { return config_; }
  std::uint64_t frames() const { return frames_; }

  /// Single-datagram helpers; return the WKC, or -1 when the frame was lost. Read data lands in `data`.
  int exchange_one(Command command, std::uint16_t adp, std::uint16_t ado, std::uint8_t* data, std::uint16_t length);

 private:
  bool fail(BringUpResult& result, int slave, std::string message, std::uint16_t code = 0);
  bool read_sii(std::uint16_t station, std::uint16_t word, std::array<std::uint8_t, 8>& data);
  bool request_state(BringUpResult& result, AlState target);

  Link& link_;
  EthercatConfig config_;
  FrameBuilder builder_;
  std::array<std::uint8_t, kMaxFrameBytes> rx_{};
  ParsedFrame reply_{};
  std::uint8_t index_ = 0x80;  // acyclic frames use the upper half of the index space
  std::uint64_t frames_ = 0;
};

}  // namespace rt::bus::ethercat
