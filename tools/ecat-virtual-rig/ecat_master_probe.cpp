// ecat-master-probe: the EtherCAT master over a real interface, measured.
//
// Brings the segment up to OP (time to OP), enables the drives through CiA 402, then runs the
// pipelined cyclic exchange at --cycle-us for --duration-s on an absolute CLOCK_MONOTONIC schedule
// (sleep, then spin the last --spin-us); a cycle that overruns is skipped, not caught up. Reports as one JSON line: time to OP, RTT of every matched
// reply (p50/p99/p99.9/max, kernel receive timestamps), frames lost, every fault counter, wake-up
// lateness and the time spent in exchange(); and, in the same run (timed before the bring-up), the simulated bus (SimBus over
// the twin, when built with it) and the in-process EtherCAT path timed for the same number of cycles.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "config/loader/ethercat_config.hpp"
#include "rt/bus/ethercat/bench_rig.hpp"
#include "rt/bus/ethercat/cia402.hpp"
#include "rt/bus/ethercat/ethercat_bus.hpp"
#include "rt/bus/ethercat/in_process_link.hpp"
#include "rt/bus/ethercat/raw_socket_link.hpp"
#include "command_line.hpp"
#include "rt_setup.hpp"
#ifdef ECAT_HAVE_TWIN
#include "rt/bus/sim/sim_bus.hpp"
#endif

using namespace rt::bus;
using namespace rt::bus::ethercat;
using nlohmann::json;

namespace {
struct Options {
  std::string interface_name;
  std::string config_path = "config/ethercat.json";
  std::uint32_t cycle_us = 0;  // 0: from config
  double duration_s = 5.0;
  int fifo = 0;
  bool busy_poll = false;
  std::int64_t spin_us = 20;
  std::size_t compare_cycles = 100000;
};

Options parse(int argc, char** argv) {
  Options o;
  ecat_tools::CommandLine cli(
      "ecat-master-probe",
      "usage: ecat-master-probe --interface IF [--config config/ethercat.json] [--cycle-us 50]\n"
      "       [--duration-s 5] [--fifo PRIO] [--busy-poll] [--spin-us 20] [--compare-cycles 100000]");
  cli.option("--interface", o.interface_name);
  cli.option("--config", o.config_path);
  cli.option("--cycle-us", o.cycle_us);
  cli.option("--duration-s", o.duration_s);
  cli.option("--fifo", o.fifo);
  cli.flag("--busy-poll", o.busy_poll);
  cli.option("--spin-us", o.spin_us);
  cli.option("--compare-cycles", o.compare_cycles);
  cli.parse(argc, argv);
  if (o.interface_name.empty()) cli.fail("--interface is required");
  if (o.duration_s <= 0) cli.fail("--duration-s must be positive");
  return o;
}

json percentiles_us(std::vector<std::int64_t> ns) {
  if (ns.empty()) return json{{"count", 0}};
  std::sort(ns.begin(), ns.end());
  const auto at = [&](double q) {
    const auto i = static_cast<std::size_t>(q * static_cast<double>(ns.size() - 1));
    return static_cast<double>(ns[i]) * 1e-3;
  };
  return json{{"count", ns.size()}, {"p50", at(0.5)}, {"p99", at(0.99)}, {"p99_9", at(0.999)},
              {"max", static_cast<double>(ns.back()) * 1e-3}};
}

// Times `cycles` exchanges of any bus (virtual time: no waiting between cycles).
json time_bus(Bus& bus, std::size_t cycles, double cycle_s) {
  std::vector<std::int64_t> spent;
  spent.reserve(cycles);
  ProcessOutputs out{};
  ProcessInputs in{};
  std::size_t not_ok = 0;
  for (std::size_t i = 0; i < cycles; ++i) {
    for (std::size_t k = 0; k < kDriveCount; ++k) {
      out.drives[k].controlword = cia402::controlword_toward_enabled(in.drives[k].statusword, out.drives[k].controlword);
    }
    const std::int64_t a = monotonic_ns();
    if (bus.exchange(out, in) != BusStatus::ok) ++not_ok;
    bus.advance_virtual_time(cycle_s);
    spent.push_back(monotonic_ns() - a);
  }
  json j = percentiles_us(std::move(spent));
  j["not_ok"] = not_ok;
  return j;
}
}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  EthercatConfig config;
  try {
    config = cfg::load_ethercat_config(o.config_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ecat-master-probe: %s\n", e.what());
    return 2;
  }
  if (o.cycle_us != 0) config.cycle_us = o.cycle_us;
  if (config.receive_timeout_us >= config.cycle_us) config.receive_timeout_us = config.cycle_us / 2;
  if (const std::string problem = validate(config); !problem.empty()) {
    std::fprintf(stderr, "ecat-master-probe: %s\n", problem.c_str());
    return 2;
  }
  std::unique_ptr<RawSocketLink> link;
  try {
    link = std::make_unique<RawSocketLink>(o.interface_name, o.busy_poll);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ecat-master-probe: %s\n", e.what());
    return 3;
  }
  ecat_tools::install_stop_handlers();
  EthercatBus bus(*link, config);
  const std::int64_t cycle_ns = static_cast<std::int64_t>(config.cycle_us) * 1000;
  const auto cycles = static_cast<std::size_t>(o.duration_s * 1e9 / static_cast<double>(cycle_ns));
  std::vector<std::int64_t> rtt;
  std::vector<std::int64_t> late;
  std::vector<std::int64_t> spent;
  rtt.reserve(cycles);
  late.reserve(cycles);
  spent.reserve(cycles);
  const std::string rt_granted = ecat_tools::try_realtime(o.fifo);
  json report = {{"tool", "ecat-master-probe"}, {"interface", o.interface_name}, {"cycle_us", config.cycle_us},
                 {"duration_s", o.duration_s}, {"scheduling", rt_granted}, {"busy_poll", o.busy_poll}};
  // Same run, simulated buses: SimBus over the twin, and the EtherCAT master over the in-process link.
  // Timed before the bring-up: afterwards the segment is in OP and its SM watchdog (100 ms) would drop
  // it to SAFE-OP while this runs, which the rig then reports at its exit.
  const std::size_t compare = std::min(o.compare_cycles, cycles);
  json compared;
#ifdef ECAT_HAVE_TWIN
  {
    rt::bus::sim::SimBus sim(rt::twin::RigSimParameters{});
    compared["sim_bus_exchange_us"] = time_bus(sim, compare, config.cycle_us * 1e-6);
  }
#endif
  {
    BenchRig bench(config.cycle_us * 1e-6);
    SlaveSegment segment(config, &bench);
    InProcessLink in_process(segment);
    EthercatBus virtual_bus(in_process, config);
    if (virtual_bus.start().ok) {
      compared["in_process_ethercat_exchange_us"] = time_bus(virtual_bus, compare, config.cycle_us * 1e-6);
    }
  }
  report["same_run_simulated"] = compared;
  const BringUpResult up = bus.start();
  report["bring_up"] = {{"ok", up.ok}, {"error", up.error}, {"slave", up.slave}, {"al_status_code", up.al_status_code},
                        {"slaves_found", up.slaves_found}, {"seconds_to_op", up.seconds_to_op}, {"frames", up.frames}};
  if (!up.ok) {
    std::printf("%s\n", report.dump().c_str());
    return 4;
  }

  std::array<std::uint64_t, 5> by_status{};
  std::uint64_t tail_ok = 0;
  std::uint64_t tail_cycles = 0;
  std::uint64_t overruns = 0;
  std::int64_t enabled_at_cycle = -1;
  ProcessOutputs out{};
  ProcessInputs in{};
  std::int64_t next = monotonic_ns() + cycle_ns;
  const std::int64_t end = next + static_cast<std::int64_t>(o.duration_s * 1e9);
  std::size_t done = 0;
  for (; done < cycles && next < end && !ecat_tools::g_stop.load(); ++done) {
    ecat_tools::sleep_until(next, o.spin_us * 1000);
    const std::int64_t woke = monotonic_ns();
    late.push_back(woke - next);
    bool all_enabled = true;
    for (std::size_t k = 0; k < kDriveCount; ++k) {
      out.drives[k].controlword = cia402::controlword_toward_enabled(in.drives[k].statusword, out.drives[k].controlword);
      all_enabled = all_enabled && cia402::decode(in.drives[k].statusword) == cia402::State::operation_enabled;
    }
    if (all_enabled && enabled_at_cycle < 0) enabled_at_cycle = static_cast<std::int64_t>(done);
    const BusStatus s = bus.exchange(out, in);
    spent.push_back(monotonic_ns() - woke);
    ++by_status[static_cast<std::size_t>(s)];
    if (end - next < 1000000000LL) {  // the last second of the run
      ++tail_cycles;
      if (s == BusStatus::ok) ++tail_ok;
    }
    if (s == BusStatus::ok) rtt.push_back(bus.last_round_trip_ns());
    next += cycle_ns;
    if (monotonic_ns() > next) {  // overran a whole cycle: skip ahead instead of bursting
      ++overruns;
      while (next < monotonic_ns()) next += cycle_ns;
    }
  }
  const FaultSnapshot f = bus.snapshot();
  report["cycles"] = done;
  report["rtt_us"] = percentiles_us(rtt);
  report["wake_late_us"] = percentiles_us(late);
  report["exchange_us"] = percentiles_us(spent);
  report["overruns"] = overruns;
  report["status_counts"] = {{"ok", by_status[0]}, {"frame_lost", by_status[1]}, {"working_counter_low", by_status[2]},
                             {"slave_not_op", by_status[3]}, {"link_down", by_status[4]}};
  report["faults"] = {{"frames_lost", f.frames_lost}, {"working_counter_low", f.working_counter_low},
                      {"slave_not_op", f.slave_not_op}, {"link_down", f.link_down}, {"drive_faults", f.drive_faults},
                      {"trips", f.trips}, {"recoveries", f.recoveries}, {"stale_frames", f.stale_frames},
                      {"tripped_at_end", f.tripped}, {"last_lrw_wkc", f.last_lrw_wkc},
                      {"expected_lrw_wkc", bus.expected_lrw_wkc()}};
  json codes = json::array();
  for (std::size_t p = 0; p < config.slaves.size(); ++p) codes.push_back(f.al_status_code[p]);
  report["faults"]["al_status_codes"] = codes;
  report["frames_lost_fraction"] = done > 0 ? static_cast<double>(f.frames_lost) / static_cast<double>(done) : 0.0;
  report["drives_enabled_after_cycles"] = enabled_at_cycle;
  report["ok_fraction_at_end"] = tail_cycles > 0 ? static_cast<double>(tail_ok) / static_cast<double>(tail_cycles) : 0.0;
  report["cycles_scheduled"] = cycles;

  std::printf("%s\n", report.dump().c_str());
  return 0;
}
