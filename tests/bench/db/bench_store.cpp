// Store benchmarks.
//   Ingest: a recording's 26 float32 channels (rt::telemetry::kChannelCount) at 20 kHz, appended as
//   chunks through the writer queue, timed to the commit (flush) in wall time. realtime_x_wall =
//   sample rate achieved per wall second / 20 kHz, i.e. how many recordings the store could keep
//   up with on this disk and load.
//   Query: decimated and raw range reads of a 60 s recording of the same 26 channels.
// The database lives under $BC_BENCH_DIR (default: the system temp dir), on disk.
#include "db/store.hpp"
#include "rt/telemetry/sample.hpp"

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <random>
#include <thread>

namespace {

constexpr std::size_t kChannels = rt::telemetry::kChannelCount;  // what the recorder stores
constexpr double kRateHz = 20000.0;
constexpr std::int64_t kPeriodNs = 50000;

std::filesystem::path bench_dir(const char* name) {
  const char* env = std::getenv("BC_BENCH_DIR");
  auto dir = (env != nullptr ? std::filesystem::path(env) : std::filesystem::temp_directory_path()) /
             (std::string("bc_db_bench_") + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

db::RunStart full_rate_run() {
  db::RunStart s;
  s.kind = "recording";
  s.sample_rate_hz = kRateHz;
  s.started_ns = 0;
  for (std::size_t c = 0; c < kChannels; ++c) {
    std::string name = "c";
    name += std::to_string(c);
    s.channels.push_back({name, "m"});
  }
  return s;
}

std::vector<float> noise_block(std::int64_t samples, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, 1e-5f);
  std::vector<float> v(kChannels * static_cast<std::size_t>(samples));
  for (auto& x : v) x = n(rng);
  return v;
}

// Arg(0): chunk length in samples. Each iteration appends 5 s of data and waits for the commit.
void BM_IngestFullRate(benchmark::State& state) {
  const std::int64_t chunk = state.range(0);
  const std::int64_t chunks_per_iter = static_cast<std::int64_t>(5 * kRateHz) / chunk;
  const auto dir = bench_dir("ingest");
  std::int64_t samples = 0;
  {
    db::Store store(dir / "store.sqlite");
    const auto run = store.begin_run(full_rate_run());
    const auto block = noise_block(chunk, 1);
    std::int64_t next = 0;
    for (auto _ : state) {
      for (std::int64_t i = 0; i < chunks_per_iter; ++i) {
        db::ChunkInput c;
        c.first_sample = next;
        c.t0_ns = next * kPeriodNs;
        c.count = chunk;
        c.data = block;  // the copy is part of what a recorder pays too
        store.append_chunk(run.id, std::move(c));
        next += chunk;
      }
      store.flush();
    }
    samples = next;
    const auto stats = store.writer_stats();
    state.counters["transactions"] = static_cast<double>(stats.transactions);
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
  state.counters["realtime_x_wall"] =
      benchmark::Counter(static_cast<double>(samples) / kRateHz, benchmark::Counter::kIsRate);
  state.counters["MB_per_s"] = benchmark::Counter(
      static_cast<double>(samples) * kChannels * 4 / 1e6, benchmark::Counter::kIsRate);
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_IngestFullRate)->Arg(1000)->Arg(2000)->Iterations(24)->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Ingest (100 ms chunks) while a dashboard-like reader keeps querying the last 10 s of the same
// run (4 channels, 2000 points): WAL readers must not stall the writer.
void BM_IngestWhileReading(benchmark::State& state) {
  const std::int64_t chunk = 2000;
  const std::int64_t chunks_per_iter = static_cast<std::int64_t>(5 * kRateHz) / chunk;
  const auto dir = bench_dir("ingest_read");
  std::int64_t samples = 0;
  std::atomic<std::int64_t> queries{0};
  {
    db::Store store(dir / "store.sqlite");
    const auto run = store.begin_run(full_rate_run());
    const auto block = noise_block(chunk, 2);
    std::atomic<bool> stop{false};
    std::atomic<std::int64_t> written_end_ns{0};
    std::thread reader([&] {
      db::SampleQuery q;
      q.channels = {"c0", "c1", "c2", "c3"};
      q.max_points = 2000;
      while (!stop) {
        const std::int64_t end = written_end_ns.load();
        if (end > 0) {
          q.from_ns = std::max<std::int64_t>(0, end - 10'000'000'000);
          q.to_ns = end;
          benchmark::DoNotOptimize(store.read_samples(run.id, q).t_ns.size());
          ++queries;
        }
      }
    });
    std::int64_t next = 0;
    for (auto _ : state) {
      for (std::int64_t i = 0; i < chunks_per_iter; ++i) {
        db::ChunkInput c;
        c.first_sample = next;
        c.t0_ns = next * kPeriodNs;
        c.count = chunk;
        c.data = block;
        store.append_chunk(run.id, std::move(c));
        next += chunk;
      }
      store.flush();
      written_end_ns = (next - 1) * kPeriodNs;
    }
    stop = true;
    reader.join();
    samples = next;
  }
  state.counters["realtime_x_wall"] =
      benchmark::Counter(static_cast<double>(samples) / kRateHz, benchmark::Counter::kIsRate);
  state.counters["reader_queries_per_s"] =
      benchmark::Counter(static_cast<double>(queries.load()), benchmark::Counter::kIsRate);
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_IngestWhileReading)->Iterations(24)->Unit(benchmark::kMillisecond)->UseRealTime();

// A 60 s recording shared by the query benchmarks.
struct Recorded {
  std::filesystem::path dir;
  std::unique_ptr<db::Store> store;
  std::int64_t run_id{};
  std::int64_t end_ns{};
  Recorded() = default;
  Recorded(const Recorded&) = delete;
  Recorded& operator=(const Recorded&) = delete;
  ~Recorded() {
    store.reset();
    std::filesystem::remove_all(dir);
  }
};

Recorded& recorded() {
  static const std::unique_ptr<Recorded> r = [] {
    auto p = std::make_unique<Recorded>();
    Recorded& x = *p;
    x.dir = bench_dir("query");
    x.store = std::make_unique<db::Store>(x.dir / "store.sqlite");
    x.run_id = x.store->begin_run(full_rate_run()).id;
    const std::int64_t chunk = 2000;
    const auto n = static_cast<std::int64_t>(60 * kRateHz);
    for (std::int64_t first = 0; first < n; first += chunk) {
      db::ChunkInput c;
      c.first_sample = first;
      c.t0_ns = first * kPeriodNs;
      c.count = chunk;
      c.data = noise_block(chunk, static_cast<unsigned>(first));
      x.store->append_chunk(x.run_id, std::move(c));
    }
    x.store->finish_run(x.run_id, "completed");
    x.end_ns = (n - 1) * kPeriodNs;
    return p;
  }();
  return *r;
}

// Arg(0): window in ms (0 = whole run); Arg(1): channels; Arg(2): max_points.
void BM_RangeQuery(benchmark::State& state) {
  auto& r = recorded();
  db::SampleQuery q;
  for (std::int64_t c = 0; c < state.range(1); ++c) {
    std::string name = "c";
    name += std::to_string(c);
    q.channels.push_back(name);
  }
  q.max_points = static_cast<int>(state.range(2));
  if (state.range(0) > 0) {
    q.from_ns = 17'123'456'789;  // mid-chunk start
    q.to_ns = *q.from_ns + state.range(0) * 1'000'000;
  }
  std::int64_t points = 0;
  bool decimated = false;
  for (auto _ : state) {
    const auto s = r.store->read_samples(r.run_id, q);
    points = static_cast<std::int64_t>(s.t_ns.size());
    decimated = s.decimated;
    benchmark::DoNotOptimize(s.t_ns.data());
  }
  state.counters["points"] = static_cast<double>(points);
  state.counters["decimated"] = decimated ? 1 : 0;
}
BENCHMARK(BM_RangeQuery)
    ->Args({0, 2, 2000})      // whole 60 s, 2 channels, to a 1000-bucket min/max plot
    ->Args({0, static_cast<std::int64_t>(kChannels), 2000})  // whole run, every channel
    ->Args({10000, 2, 2000})  // 10 s window
    ->Args({1000, 4, 2000})   // 1 s window: buckets cut chunks
    ->Args({50, 4, 2000})     // 50 ms: raw samples
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
