// ecat-virtual-rig: behaves like the machine's EtherCAT slaves on a network interface.
//
// Six emulated ESCs (register space, SII generated from config/ethercat.json, AL state machine, FMMU
// mapping, exact working counters) process every EtherCAT frame that arrives on --interface and send
// it back. Behind the slaves sits a rig: the digital twin over SimBus (--backend twin, default when
// built with rt/bus/sim) or the bench rig (--backend bench: CiA 402 drives with first-order current
// response, rotor resting on the backup bearings). Each frame that carries process data advances
// the rig by one cycle. Faults can be scheduled for tests (--slave-error-at-s, --drive-fault-at-s),
// raised at once with SIGUSR1 (a drive fault on --drive-fault-drive, code 0x2310), or requested one
// per line on stdin (--commands-on-stdin, fault_commands.hpp), applied before the next frame.
//
// Time: by default the slaves' SM watchdogs run on the wall clock (as real ESCs) while the twin
// steps once per process-data frame. With --lockstep (for a master in CycleTiming::lockstep, the
// server's --rig-clock virtual) the rig's time is the master's: while the link is up, watchdogs and
// twin advance one cycle per process-data frame, so a master that is paused (SIGSTOP, a host stall)
// pauses the experiment; while the link is down they run on the wall clock, the drives applying
// their last outputs until the watchdog takes them to SAFE-OP, as on a real segment.
// On exit (signal or --duration-s) a JSON summary goes to stdout.
#include <array>
#include <atomic>
#include <csignal>
#include <chrono>
#include <cstdio>
#include <functional>
#include <cstring>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "config/loader/ethercat_config.hpp"
#include "rt/bus/ethercat/bench_rig.hpp"
#include "rt/bus/ethercat/raw_socket_link.hpp"
#include "rt/bus/ethercat/slave_segment.hpp"
#include "command_line.hpp"
#include "fault_commands.hpp"
#include "rt_setup.hpp"
#ifdef ECAT_HAVE_TWIN
#include "config/loader/rig_sim_config.hpp"
#include "rt/bus/sim/sim_bus.hpp"
#endif

using namespace rt::bus;
using namespace rt::bus::ethercat;

namespace {
// SIGUSR1: fault the --drive-fault-drive now (tests that cannot know the rig's clock send it).
std::atomic<bool> g_drive_fault_requested{false};
void on_drive_fault_signal(int) { g_drive_fault_requested.store(true); }

/// Fault commands read from stdin by a reader thread, taken by the frame loop between frames.
class CommandInbox {
 public:
  void start() {
    std::thread([this] {
      for (std::string line; std::getline(std::cin, line);) {
        if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
        ecat_tools::FaultCommand c;
        const std::string problem = ecat_tools::parse_fault_command(line, c);
        if (!problem.empty()) {
          std::fprintf(stderr, "ecat-virtual-rig: command refused: %s\n", problem.c_str());
          continue;
        }
        std::lock_guard lock(mutex_);
        queue_.push_back(c);
        pending_.store(true, std::memory_order_release);
      }
    }).detach();
  }
  bool take(std::vector<ecat_tools::FaultCommand>& out) {
    if (!pending_.load(std::memory_order_acquire)) return false;
    std::lock_guard lock(mutex_);
    out.swap(queue_);
    queue_.clear();
    pending_.store(false, std::memory_order_relaxed);
    return !out.empty();
  }

 private:
  std::mutex mutex_;
  std::vector<ecat_tools::FaultCommand> queue_;
  std::atomic<bool> pending_{false};
};

struct Options {
  std::string interface_name;
  std::string config_path = "config/ethercat.json";
  std::string backend;
  std::string rig_sim_path;  // empty: the twin's nominal (paper Table 1) parameters
  bool busy_poll = false;
  bool lockstep = false;
  bool commands_on_stdin = false;
  int fifo = 0;
  double duration_s = 0.0;
  double slave_error_at_s = -1.0;
  int slave_error_position = 2;
  double drive_fault_at_s = -1.0;
  int drive_fault_drive = 3;
};

/// True when the frame holds a logical (process data) datagram: one application cycle of the rig.
bool carries_process_data(std::span<std::uint8_t> frame) {
  ParsedFrame parsed;  // parsing only reads the frame
  if (FrameParser::parse(frame, parsed) != ParseError::ok) return false;
  for (std::size_t i = 0; i < parsed.count; ++i) {
    const Command c = parsed.datagrams[i].command;
    if (c == Command::lrw || c == Command::lwr || c == Command::lrd) return true;
  }
  return false;
}

Options parse(int argc, char** argv) {
  Options o;
  ecat_tools::CommandLine cli(
      "ecat-virtual-rig",
      "usage: ecat-virtual-rig --interface IF [--config config/ethercat.json] [--backend twin|bench]\n"
      "       [--rig-sim config/rig-sim.json] [--busy-poll] [--fifo PRIO] [--duration-s S] [--lockstep]\n"
      "       [--commands-on-stdin] [--slave-error-at-s T [--slave-error-position P]]\n"
      "       [--drive-fault-at-s T [--drive-fault-drive K]]");
  cli.option("--interface", o.interface_name);
  cli.option("--config", o.config_path);
  cli.option("--backend", o.backend);
  cli.option("--rig-sim", o.rig_sim_path);
  cli.flag("--busy-poll", o.busy_poll);
  cli.flag("--lockstep", o.lockstep);
  cli.flag("--commands-on-stdin", o.commands_on_stdin);
  cli.option("--fifo", o.fifo);
  cli.option("--duration-s", o.duration_s);
  cli.option("--slave-error-at-s", o.slave_error_at_s);
  cli.option("--slave-error-position", o.slave_error_position);
  cli.option("--drive-fault-at-s", o.drive_fault_at_s);
  cli.option("--drive-fault-drive", o.drive_fault_drive);
  cli.parse(argc, argv);
  if (o.interface_name.empty()) cli.fail("--interface is required");
  if (o.slave_error_position < 0 || o.slave_error_position > 5) cli.fail("--slave-error-position must be 0..5");
  if (o.drive_fault_drive < 0 || o.drive_fault_drive > 4) cli.fail("--drive-fault-drive must be 0..4");
#ifdef ECAT_HAVE_TWIN
  if (o.backend.empty()) o.backend = "twin";
#else
  if (o.backend.empty()) o.backend = "bench";
  if (o.backend == "twin") cli.fail("built without rt/bus/sim: --backend twin is not available");
#endif
  if (o.backend != "twin" && o.backend != "bench") cli.fail("--backend must be twin or bench");
  if (!o.rig_sim_path.empty() && o.backend != "twin") cli.fail("--rig-sim needs --backend twin");
  return o;
}
}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  EthercatConfig config;
  try {
    config = cfg::load_ethercat_config(o.config_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ecat-virtual-rig: %s\n", e.what());
    return 2;
  }
  const double cycle_s = config.cycle_us * 1e-6;
  std::unique_ptr<BenchRig> bench;
  std::unique_ptr<Bus> backend_owner;
  Bus* backend = nullptr;
  std::function<void(DriveIndex, std::uint16_t)> drive_fault;
  std::function<void(DriveIndex)> overcurrent = [](DriveIndex) {
    std::fprintf(stderr, "ecat-virtual-rig: overcurrent needs --backend twin\n");
  };
  if (o.backend == "bench") {
    bench = std::make_unique<BenchRig>(cycle_s);
    backend = bench.get();
    drive_fault = [&](DriveIndex d, std::uint16_t code) { bench->inject_drive_fault(d, code); };
  }
#ifdef ECAT_HAVE_TWIN
  std::unique_ptr<sim::SimBus> twin_bus;
  if (o.backend == "twin") {
    // The twin's true rig: the same file the server's --rig sim uses, or the nominal Table 1 values.
    rt::twin::RigSimParameters parameters;
    if (!o.rig_sim_path.empty()) {
      try {
        parameters = cfg::load_rig_sim_config(o.rig_sim_path);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "ecat-virtual-rig: %s\n", e.what());
        return 2;
      }
    }
    twin_bus = std::make_unique<sim::SimBus>(parameters, sim::StepMode::on_exchange, 0);
    backend = twin_bus.get();
    drive_fault = [&](DriveIndex d, std::uint16_t code) { twin_bus->inject_drive_fault(d, code); };
    overcurrent = [&](DriveIndex d) { twin_bus->inject_overcurrent(d); };
  }
#endif
  SlaveSegment segment(config, backend);
  std::unique_ptr<RawSocketLink> link;
  try {
    link = std::make_unique<RawSocketLink>(o.interface_name, o.busy_poll);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ecat-virtual-rig: %s\n", e.what());
    return 3;
  }
  ecat_tools::install_stop_handlers();
  std::signal(SIGUSR1, on_drive_fault_signal);
  const std::string rt_granted = ecat_tools::try_realtime(o.fifo);
  std::fprintf(stderr, "ecat-virtual-rig: %zu slaves on %s, backend %s, %s\n", segment.size(), o.interface_name.c_str(),
               o.backend.c_str(), rt_granted.c_str());

  CommandInbox inbox;
  if (o.commands_on_stdin) inbox.start();
  std::vector<ecat_tools::FaultCommand> commands;
  std::uint32_t replies_to_drop = 0, frames_to_drop = 0, short_wkc_frames = 0;
  std::uint64_t replies_dropped = 0, frames_dropped = 0, outage_cycles = 0;

  std::array<std::uint8_t, kMaxFrameBytes> frame{};
  const std::int64_t start = monotonic_ns();
  std::int64_t last = start;
  double outage_s = 0.0;  // lockstep: wall time of a link outage not yet run as cycles
  std::uint64_t replies = 0;
  std::uint64_t send_failures = 0;
  // The slaves' AL states right after the last frame the master sent: at exit they may already
  // have dropped to SAFE-OP by their SM watchdog (no frames since the master stopped).
  std::array<AlState, 8> states_at_last_frame{};
  bool slave_error_done = o.slave_error_at_s < 0;
  bool drive_fault_done = o.drive_fault_at_s < 0;
  while (!ecat_tools::g_stop.load()) {
    const int n = link->receive(frame, monotonic_ns() + (o.lockstep ? 1000000 : 5000000));
    const std::int64_t now = monotonic_ns();
    const double t = static_cast<double>(now - start) * 1e-9;
    const double elapsed_s = static_cast<double>(now - last) * 1e-9;
    last = now;
    if (!o.lockstep) {
      segment.advance_time(elapsed_s);
    } else if (n <= 0 && !link->is_up()) {
      // Link outage: the segment's drives run on without frames, on the wall clock.
      for (outage_s += elapsed_s; outage_s >= cycle_s; outage_s -= cycle_s, ++outage_cycles)
        segment.run_without_frame(cycle_s);
    } else {
      outage_s = 0.0;
    }
    if (inbox.take(commands)) {
      for (const ecat_tools::FaultCommand& c : commands) {
        using K = ecat_tools::FaultCommand::Kind;
        switch (c.kind) {
          case K::drop_replies: replies_to_drop = c.count; break;
          case K::drop_frames: frames_to_drop = c.count; break;
          case K::short_wkc: short_wkc_frames = c.count; break;
          case K::slave_error: segment.slave(c.target).inject_error(AlState::safe_op, 0x001A); break;
          case K::drive_fault: drive_fault(static_cast<DriveIndex>(c.target), c.code); break;
          case K::overcurrent: overcurrent(static_cast<DriveIndex>(c.target)); break;
        }
      }
      commands.clear();
    }
    if (!slave_error_done && t >= o.slave_error_at_s) {
      segment.slave(static_cast<std::size_t>(o.slave_error_position)).inject_error(AlState::safe_op, 0x001A);
      slave_error_done = true;
    }
    if ((!drive_fault_done && t >= o.drive_fault_at_s) || g_drive_fault_requested.exchange(false)) {
      drive_fault(static_cast<DriveIndex>(o.drive_fault_drive), 0x2310);
      drive_fault_done = true;
    }
    if (n > 0 && frames_to_drop > 0) {
      --frames_to_drop;
      ++frames_dropped;
    } else if (n > 0) {
      const std::span<std::uint8_t> f(frame.data(), static_cast<std::size_t>(n));
      const bool process_data = carries_process_data(f);
      if (o.lockstep && process_data) segment.advance_time(cycle_s);  // the rig's time is the master's
      const bool bypass = process_data && short_wkc_frames > 0;
      if (bypass) --short_wkc_frames;
      segment.slave(0).set_bypassed(bypass);
      if (segment.process(f)) {
        if (process_data && replies_to_drop > 0) {
          --replies_to_drop;
          ++replies_dropped;
        } else if (link->send(f) == SendResult::ok) {
          ++replies;
        } else {
          ++send_failures;
        }
        for (std::size_t p = 0; p < segment.size() && p < states_at_last_frame.size(); ++p)
          states_at_last_frame[p] = segment.slave(p).state();
      }
      segment.slave(0).set_bypassed(false);
    } else if (n < 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));  // link down: wait for it
    }
    if (o.duration_s > 0 && t >= o.duration_s) break;
  }
  nlohmann::json summary = {
      {"tool", "ecat-virtual-rig"},
      {"interface", o.interface_name},
      {"backend", o.backend},
      {"rig_parameters", o.rig_sim_path.empty() ? std::string("nominal") : o.rig_sim_path},
      {"scheduling", rt_granted},
      {"frames_processed", segment.frames_processed()},
      {"frames_rejected", segment.frames_rejected()},
      {"replies_sent", replies},
      {"send_failures", send_failures},
      {"application_cycles", segment.application_cycles()},
      {"lockstep", o.lockstep},
      {"replies_dropped", replies_dropped},
      {"frames_dropped", frames_dropped},
      {"outage_cycles", outage_cycles},
  };
  nlohmann::json states = nlohmann::json::array();
  for (std::size_t p = 0; p < segment.size(); ++p) states.push_back(to_string(segment.slave(p).state()));
  summary["slave_states"] = states;
  nlohmann::json at_last_frame = nlohmann::json::array();
  for (std::size_t p = 0; p < segment.size() && p < states_at_last_frame.size(); ++p)
    at_last_frame.push_back(to_string(states_at_last_frame[p]));
  summary["slave_states_at_last_frame"] = at_last_frame;
  std::printf("%s\n", summary.dump().c_str());
  return 0;
}
