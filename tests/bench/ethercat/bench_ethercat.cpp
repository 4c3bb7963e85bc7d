// Per-cycle CPU cost of the master: `EthercatBus::exchange` against a link that replays a recorded
// healthy reply (so only the master's work is timed: parse + checks + input copy + frame build +
// "send" as a memcpy), the emulated slaves processing one cyclic frame, the frame codec alone, and the
// whole in-process cycle (master + six slaves + bench rig).
#include <benchmark/benchmark.h>

#include <cstring>

#include "rt/bus/ethercat/bench_rig.hpp"
#include "rt/bus/ethercat/ethercat_bus.hpp"
#include "rt/bus/ethercat/in_process_link.hpp"
#include "tests/support/ethercat_machine_config.hpp"

using namespace rt::bus;
using namespace rt::bus::ethercat;

namespace {
// Passes every frame through the real segment while recording, then (replaying) answers each frame
// with the recorded reply, patching index and sequence tag: no slave work inside the timed loop.
class ReplayLink final : public Link {
 public:
  explicit ReplayLink(SlaveSegment& segment) : segment_(segment) {}
  SendResult send(std::span<const std::uint8_t> frame) override {
    std::memcpy(reply_.data(), frame.data(), frame.size());
    size_ = frame.size();
    if (!replaying_) {
      segment_.process(std::span<std::uint8_t>(reply_.data(), size_));
      std::memcpy(recorded_.data(), reply_.data(), size_);
      recorded_size_ = size_;
    } else if (size_ == recorded_size_) {
      // Keep the new frame's headers (index, tag); take the slaves' data and WKCs from the recording.
      ParsedFrame now;
      ParsedFrame then;
      std::array<std::uint8_t, kMaxFrameBytes> copy = recorded_;
      FrameParser::parse(std::span<std::uint8_t>(reply_.data(), size_), now);
      FrameParser::parse(std::span<std::uint8_t>(copy.data(), recorded_size_), then);
      for (std::size_t i = 0; i < now.count && i < then.count; ++i) {
        if (now.datagrams[i].command == Command::nop) continue;
        std::memcpy(now.datagrams[i].data, then.datagrams[i].data, now.datagrams[i].length);
        now.datagrams[i].set_wkc(then.datagrams[i].wkc());
      }
    }
    pending_ = true;
    return SendResult::ok;
  }
  int receive(std::span<std::uint8_t> buffer, std::int64_t) override {
    if (!pending_) return 0;
    pending_ = false;
    std::memcpy(buffer.data(), reply_.data(), size_);
    return static_cast<int>(size_);
  }
  bool is_up() override { return true; }
  std::array<std::uint8_t, 6> mac() const override { return {2, 0, 0, 0, 0, 1}; }
  void start_replay() { replaying_ = true; }

 private:
  SlaveSegment& segment_;
  std::array<std::uint8_t, kMaxFrameBytes> reply_{};
  std::array<std::uint8_t, kMaxFrameBytes> recorded_{};
  std::size_t size_ = 0;
  std::size_t recorded_size_ = 0;
  bool pending_ = false;
  bool replaying_ = false;
};
}  // namespace

static void BM_MasterCycle(benchmark::State& state) {
  const EthercatConfig config = ecat_test::machine_config();
  BenchRig bench;
  SlaveSegment segment(config, &bench);
  ReplayLink link(segment);
  EthercatBus bus(link, config);
  if (!bus.start().ok) state.SkipWithError("bring-up failed");
  ProcessOutputs out{};
  ProcessInputs in{};
  for (int i = 0; i < 10; ++i) bus.exchange(out, in);
  link.start_replay();
  std::int32_t ref = 0;
  for (auto _ : state) {
    out.drives[1].current_ref_b_ma = ++ref;
    benchmark::DoNotOptimize(bus.exchange(out, in));
    benchmark::DoNotOptimize(in);
  }
  if (bus.snapshot().frames_lost + bus.snapshot().working_counter_low + bus.snapshot().slave_not_op != 0) {
    state.SkipWithError("replayed cycles were not healthy");
  }
}
BENCHMARK(BM_MasterCycle);

static void BM_InProcessCycleMasterPlusSlaves(benchmark::State& state) {
  const EthercatConfig config = ecat_test::machine_config();
  BenchRig bench;
  SlaveSegment segment(config, &bench);
  InProcessLink link(segment);
  EthercatBus bus(link, config);
  if (!bus.start().ok) state.SkipWithError("bring-up failed");
  ProcessOutputs out{};
  ProcessInputs in{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(bus.exchange(out, in));
    bus.advance_virtual_time(50e-6);
  }
}
BENCHMARK(BM_InProcessCycleMasterPlusSlaves);

static void BM_SlavesProcessCyclicFrame(benchmark::State& state) {
  const EthercatConfig config = ecat_test::machine_config();
  SlaveSegment segment(config, nullptr);
  InProcessLink link(segment);
  Master master(link, config);
  if (!master.bring_up().ok) state.SkipWithError("bring-up failed");
  FrameBuilder b;
  b.begin({0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}, {2, 0, 0, 0, 0, 1});
  b.add(Command::lrw, 1, config.logical_base, static_cast<std::uint16_t>(kLogicalImageBytes));
  b.add(Command::brd, 1, 0, 0x0130, 2);
  b.add(Command::nop, 1, 7u, 0);
  const auto f = b.finish();
  std::array<std::uint8_t, kMaxFrameBytes> frame{};
  for (auto _ : state) {
    std::memcpy(frame.data(), f.data(), f.size());
    benchmark::DoNotOptimize(segment.process(std::span<std::uint8_t>(frame.data(), f.size())));
  }
}
BENCHMARK(BM_SlavesProcessCyclicFrame);

static void BM_ParseCyclicFrame(benchmark::State& state) {
  FrameBuilder b;
  b.begin({0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}, {2, 0, 0, 0, 0, 1});
  b.add(Command::lrw, 1, 0x10000u, static_cast<std::uint16_t>(kLogicalImageBytes));
  b.add(Command::brd, 1, 0, 0x0130, 2);
  b.add(Command::nop, 1, 7u, 0);
  const auto f = b.finish();
  std::array<std::uint8_t, kMaxFrameBytes> frame{};
  std::memcpy(frame.data(), f.data(), f.size());
  ParsedFrame p;
  for (auto _ : state) {
    benchmark::DoNotOptimize(FrameParser::parse(std::span<std::uint8_t>(frame.data(), f.size()), p));
  }
}
BENCHMARK(BM_ParseCyclicFrame);

BENCHMARK_MAIN();
