// ecat-virtual-rig: behaves like the machine's EtherCAT slaves on a network interface.
//
// Six emulated ESCs (register space, SII generated from config/ethercat.json, AL state machine, FMMU
// mapping, exact working counters) process every EtherCAT frame that arrives on --interface and send
// it back. Behind the slaves sits a rig: the digital twin over SimBus (--backend twin, default when
// built with rt/bus/sim) or the bench rig (--backend bench: CiA 402 drives with first-order current
// response, rotor resting on the backup bearings). Each frame that carries process data advances
// the rig by one cycle. Faults can be scheduled for tests (--slave-error-at-s, --drive-fault-at-s),
// or a drive fault raised at once with SIGUSR1 (on --drive-fault-drive, code 0x2310).
// On exit (signal or --duration-s) a JSON summary goes to stdout.
#include <array>
#include <atomic>
#include <csignal>
#include <chrono>
#include <cstdio>
#include <functional>
#include <cstring>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "config/loader/ethercat_config.hpp"
#include "rt/bus/ethercat/bench_rig.hpp"
#include "rt/bus/ethercat/raw_socket_link.hpp"
#include "rt/bus/ethercat/slave_segment.hpp"
#include "command_line.hpp"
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

struct Options {
  std::string interface_name;
  std::string config_path = "config/ethercat.json";
  std::string backend;
  std::string rig_sim_path;  // empty: the twin's nominal (paper Table 1) parameters
  bool busy_poll = false;
  int fifo = 0;
  double duration_s = 0.0;
  double slave_error_at_s = -1.0;
  int slave_error_position = 2;
  double drive_fault_at_s = -1.0;
  int drive_fault_drive = 3;
};

Options parse(int argc, char** argv) {
  Options o;
  ecat_tools::CommandLine cli(
      "ecat-virtual-rig",
      "usage: ecat-virtual-rig --interface IF [--config config/ethercat.json] [--backend twin|bench]\n"
      "       [--rig-sim config/rig-sim.json] [--busy-poll] [--fifo PRIO] [--duration-s S]\n"
      "       [--slave-error-at-s T [--slave-error-position P]] [--drive-fault-at-s T [--drive-fault-drive K]]");
  cli.option("--interface", o.interface_name);
  cli.option("--config", o.config_path);
  cli.option("--backend", o.backend);
  cli.option("--rig-sim", o.rig_sim_path);
  cli.flag("--busy-poll", o.busy_poll);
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

  std::array<std::uint8_t, kMaxFrameBytes> frame{};
  const std::int64_t start = monotonic_ns();
  std::int64_t last = start;
  std::uint64_t replies = 0;
  std::uint64_t send_failures = 0;
  // The slaves' AL states right after the last frame the master sent: at exit they may already
  // have dropped to SAFE-OP by their SM watchdog (no frames since the master stopped).
  std::array<AlState, 8> states_at_last_frame{};
  bool slave_error_done = o.slave_error_at_s < 0;
  bool drive_fault_done = o.drive_fault_at_s < 0;
  while (!ecat_tools::g_stop.load()) {
    const int n = link->receive(frame, monotonic_ns() + 5000000);
    const std::int64_t now = monotonic_ns();
    const double t = static_cast<double>(now - start) * 1e-9;
    segment.advance_time(static_cast<double>(now - last) * 1e-9);
    last = now;
    if (!slave_error_done && t >= o.slave_error_at_s) {
      segment.slave(static_cast<std::size_t>(o.slave_error_position)).inject_error(AlState::safe_op, 0x001A);
      slave_error_done = true;
    }
    if ((!drive_fault_done && t >= o.drive_fault_at_s) || g_drive_fault_requested.exchange(false)) {
      drive_fault(static_cast<DriveIndex>(o.drive_fault_drive), 0x2310);
      drive_fault_done = true;
    }
    if (n > 0) {
      const std::span<std::uint8_t> f(frame.data(), static_cast<std::size_t>(n));
      if (segment.process(f)) {
        if (link->send(f) == SendResult::ok) ++replies;
        else ++send_failures;
        for (std::size_t p = 0; p < segment.size() && p < states_at_last_frame.size(); ++p)
          states_at_last_frame[p] = segment.slave(p).state();
      }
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
