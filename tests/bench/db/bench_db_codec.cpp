// Compact chunks on real recordings (docs/storage.md, "Compact samples"): for every run with samples
// in a database recorded by bc-server (tests/bench/db/bench_record_twin_runs.py), the storage of today's
// plain float32 chunks and of compact ones, per channel how it was coded, its bits per sample and
// the measured entropy of its prediction residuals (the floor for a coder of this kind); then
// ingest through the store (CPU seconds of the whole process, writer thread included) and reads
// of a 10 s window, compact against plain.
//   bench_db_codec RECORDING.sqlite [LABEL]     (BC_BENCH_DIR: where the scratch stores go)
#include "db/chunk_codec.hpp"
#include "db/sqlite.hpp"
#include "db/storage_budget.hpp"
#include "db/store.hpp"

#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

double wall_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Shannon entropy (bits per value) of the empirical distribution of `v`.
double empirical_entropy(const std::vector<std::int64_t>& v, int shift) {
  if (v.empty()) return 0.0;
  std::map<std::int64_t, std::int64_t> hist;
  for (const auto x : v) ++hist[x >> shift];
  double h = 0.0;
  const auto n = static_cast<double>(v.size());
  for (const auto& [x, count] : hist) {
    const double p = static_cast<double>(count) / n;
    h -= p * std::log2(p);
  }
  return h;
}

// Entropy estimate of residuals: the empirical entropy of r >> s plus s uniform low bits, with the
// smallest s that leaves at most n/64 distinct values (an empirical entropy of n values cannot
// exceed log2 n, so the raw histogram says nothing about noise wider than the sample count).
double entropy_bits(const std::vector<std::int64_t>& v) {
  for (int shift = 0; shift < 64; ++shift) {
    std::map<std::int64_t, int> distinct;
    bool few = true;
    for (const auto x : v) {
      distinct[x >> shift] = 1;
      if (distinct.size() > v.size() / 64 + 1) {
        few = false;
        break;
      }
    }
    if (few) return empirical_entropy(v, shift) + shift;
  }
  return 64.0;
}

struct ChannelTotals {
  std::size_t bytes = 0;
  std::map<std::string, int> codings;
  std::vector<std::int64_t> r0, r1, r2;  // residuals of orders 0 (chunk minimum), 1 and 2
};

// A stretch of one run's chunks measured together: a run, or one phase of a lift-up recording.
struct Part {
  std::string label;
  std::int64_t plain = 0, compact = 0, samples = 0;
  double encode_cpu = 0, decode_cpu = 0;
  std::vector<ChannelTotals> channels;
};

std::filesystem::path scratch(const char* name) {
  const char* env = std::getenv("BC_BENCH_DIR");
  auto dir = (env != nullptr ? std::filesystem::path(env) : std::filesystem::temp_directory_path()) /
             (std::string("bc_codec_bench_") + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

struct ReadTimes {
  double raw_wall_ms, raw_cpu_ms, decimated_wall_ms, decimated_cpu_ms, chunks_wall_ms, chunks_cpu_ms;
};

// Median of 5 of each read of the window [from, to], all channels.
ReadTimes time_reads(db::Store& store, std::int64_t run, std::int64_t from, std::int64_t to) {
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::vector<double> rw, rc, dw, dc, cw, cc;
  db::SampleQuery raw;
  raw.from_ns = from;
  raw.to_ns = to;
  raw.max_points = db::kMaxPoints;
  db::SampleQuery dec = raw;
  dec.max_points = 2000;
  const auto run_rec = store.get_run(run);
  const double period = 1e9 / run_rec.sample_rate_hz;
  for (int i = 0; i < 5; ++i) {
    double w = wall_s(), c = thread_cpu_s();
    const auto a = store.read_samples(run, raw);
    rw.push_back((wall_s() - w) * 1e3);
    rc.push_back((thread_cpu_s() - c) * 1e3);
    if (a.decimated) std::fprintf(stderr, "raw window came back decimated\n");
    w = wall_s(), c = thread_cpu_s();
    store.read_samples(run, dec);
    dw.push_back((wall_s() - w) * 1e3);
    dc.push_back((thread_cpu_s() - c) * 1e3);
    w = wall_s(), c = thread_cpu_s();
    const auto first = static_cast<std::int64_t>(std::llround(static_cast<double>(from - run_rec.started_ns) / period));
    store.read_chunks(run, std::max<std::int64_t>(0, first), static_cast<std::int64_t>(std::llround(static_cast<double>(to - from) / period)));
    cw.push_back((wall_s() - w) * 1e3);
    cc.push_back((thread_cpu_s() - c) * 1e3);
  }
  return {median(rw), median(rc), median(dw), median(dc), median(cw), median(cc)};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s RECORDING.sqlite [LABEL]\n", argv[0]);
    return 2;
  }
  const std::string label = argc > 2 ? argv[2] : "recording";
  db::Store source(argv[1]);
  db::RunQuery q;
  q.page_size = 1000;
  const auto runs = source.list_runs(q).runs;
  // Phases of a lift-up recording, chunk by chunk, from its own channels: identifying while the
  // excitation flag is set in any sample, rotating while the speed exceeds 1 rad/s, else levitating.
  // (Not from the other runs' start and end times: in virtual time the rig runs ahead of the wall
  // clock those are stamped with.)
  constexpr std::uint32_t kExcitationActive = 1u << 6;  // rt/telemetry/sample.hpp flag::excitation_active
  const auto phase_of = [&](const db::RunRecord& run, const db::ChunkRecord& ch) -> std::string {
    if (run.kind != "liftup") return run.kind;
    std::optional<std::size_t> flags, speed;
    for (std::size_t c = 0; c < run.channels.size(); ++c) {
      if (run.channels[c].name == "flags") flags = c;
      if (run.channels[c].name == "speed_rad_s") speed = c;
    }
    const auto count = static_cast<std::size_t>(ch.count);
    if (flags)
      for (std::size_t k = 0; k < count; ++k)
        if (static_cast<std::uint32_t>(ch.data[*flags * count + k]) & kExcitationActive) return "identifying";
    if (speed)
      for (std::size_t k = 0; k < count; ++k)
        if (std::fabs(ch.data[*speed * count + k]) > 1.0f) return "rotating";
    return "levitating";
  };
  std::printf("# %s: %s\n\n", label.c_str(), argv[1]);
  std::vector<Part> parts;
  std::int64_t all_plain = 0, all_compact = 0;
  for (const auto& run : runs) {
    if (run.chunk_count == 0) continue;
    const auto chunks = source.read_chunks(run.id);
    const std::size_t nch = run.channels.size();
    std::map<std::string, Part> by_phase;
    std::vector<std::int64_t> ints;
    std::vector<db::codec::ChannelReport> report;
    std::vector<float> back;
    for (const auto& ch : chunks) {
      const std::string phase = phase_of(run, ch);
      Part& part = by_phase[phase];
      if (part.channels.empty()) {
        part.channels.resize(nch);
        part.label = "run " + std::to_string(run.id) + " " + run.kind + (phase != run.kind ? ": " + phase : "");
      }
      const auto count = static_cast<std::size_t>(ch.count);
      part.samples += ch.count;
      double c0 = thread_cpu_s();
      const auto bytes = db::codec::encode_compact(ch.data, nch, count, &report);
      part.encode_cpu += thread_cpu_s() - c0;
      back.resize(ch.data.size());
      c0 = thread_cpu_s();
      db::codec::decode_compact(bytes, nch, count, back);
      part.decode_cpu += thread_cpu_s() - c0;
      if (std::memcmp(back.data(), ch.data.data(), back.size() * sizeof(float)) != 0) {
        std::fprintf(stderr, "run %lld chunk %lld: decoded values differ\n", static_cast<long long>(run.id),
                     static_cast<long long>(ch.first_sample));
        return 1;
      }
      part.plain += db::chunk_storage_bytes(static_cast<std::int64_t>(ch.data.size() * 4), static_cast<std::int64_t>(nch * 8), 4096);
      part.compact += db::chunk_storage_bytes(std::min<std::int64_t>(static_cast<std::int64_t>(bytes.size()),
                                                                     static_cast<std::int64_t>(ch.data.size() * 4)),
                                              static_cast<std::int64_t>(nch * 8), 4096);
      for (std::size_t c = 0; c < nch; ++c) {
        auto& t = part.channels[c];
        t.bytes += report[c].bytes;
        std::string coding = db::codec::to_string(report[c].coding);
        if (report[c].coding == db::codec::ChannelCoding::scaled_integer) {
          const double sc = db::codec::kScales[report[c].scale_id];
          coding += sc == 1.0 ? " (x1)" : sc == 1e-9 ? " (nm)" : sc == 1e-3 ? " (mA)" : " (encoder)";
        }
        ++t.codings[coding];
        db::codec::to_integers(std::span<const float>(ch.data).subspan(c * count, count), ints);
        const std::int64_t lo = *std::min_element(ints.begin(), ints.end());
        for (std::size_t k = 0; k < count; ++k) t.r0.push_back(ints[k] - lo);
        for (std::size_t k = 1; k < count; ++k) t.r1.push_back(ints[k] - ints[k - 1]);
        for (std::size_t k = 2; k < count; ++k) t.r2.push_back(ints[k] - 2 * ints[k - 1] + ints[k - 2]);
      }
    }
    for (auto& [phase, part] : by_phase) {
      all_plain += part.plain;
      all_compact += part.compact;
      parts.push_back(std::move(part));
    }
    (void)nch;
  }
  std::printf("| part | s | float32 chunks | compact | ratio | encode CPU per s | decode CPU per s |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const auto& part : parts) {
    const double seconds = static_cast<double>(part.samples) / 20000.0;
    std::printf("| %s | %.1f | %.2f MB | %.2f MB | **%.2fx** | %.1f ms | %.1f ms |\n", part.label.c_str(), seconds,
                static_cast<double>(part.plain) / 1e6, static_cast<double>(part.compact) / 1e6,
                static_cast<double>(part.plain) / static_cast<double>(part.compact), part.encode_cpu * 1e3 / seconds,
                part.decode_cpu * 1e3 / seconds);
  }
  std::printf("\nall: float32 %.2f MB, compact %.2f MB: **%.2fx** smaller\n\n", static_cast<double>(all_plain) / 1e6,
              static_cast<double>(all_compact) / 1e6, static_cast<double>(all_plain) / static_cast<double>(all_compact));
  for (const auto& part : parts) {
    if (part.samples < 40'000) continue;  // captures: too short to say much per channel
    const db::RunRecord* run = nullptr;
    for (const auto& r : runs)
      if (part.label.rfind("run " + std::to_string(r.id) + " ", 0) == 0) run = &r;
    std::printf("%s: bits per sample, stored and the entropy of the prediction residuals (order 0 / 1 / 2)\n\n",
                part.label.c_str());
    std::printf("| channel | coded as (chunks) | stored | entropy 0 / 1 / 2 |\n|---|---|---|---|\n");
    double stored = 0, floor = 0;
    for (std::size_t c = 0; c < part.channels.size(); ++c) {
      const auto& t = part.channels[c];
      std::string codings;
      for (const auto& [k, n] : t.codings) codings += (codings.empty() ? "" : ", ") + k + " " + std::to_string(n);
      const double bits = 8.0 * static_cast<double>(t.bytes) / static_cast<double>(part.samples);
      const double h0 = entropy_bits(t.r0), h1 = entropy_bits(t.r1), h2 = entropy_bits(t.r2);
      stored += bits;
      floor += std::min({h0, h1, h2});
      std::printf("| %s | %s | %.2f | %.2f / %.2f / %.2f |\n", run->channels[c].name.c_str(), codings.c_str(), bits, h0,
                  h1, h2);
    }
    std::printf("| all | | %.1f of %zu | %.1f |\n\n", stored, 32 * part.channels.size(), floor);
  }

  // Ingest and reads on the longest run, through the store, compact against plain.
  const db::RunRecord* longest = nullptr;
  for (const auto& r : runs)
    if (r.chunk_count > 0 && (longest == nullptr || r.sample_count > longest->sample_count)) longest = &r;
  if (longest == nullptr) return 0;
  const auto chunks = source.read_chunks(longest->id);
  std::printf("ingest and reads: run %lld (%s, %.1f s, %zu channels)\n\n", static_cast<long long>(longest->id),
              longest->kind.c_str(), static_cast<double>(longest->sample_count) / longest->sample_rate_hz,
              longest->channels.size());
  std::printf("| store | ingest wall | ingest CPU (process) | x real time per CPU s | 10 s raw wall / CPU | 10 s 2000 pts wall / CPU | 10 s chunks wall / CPU |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  struct Accounting {
    const char* store;
    std::int64_t accounted, pages;
  };
  std::vector<Accounting> accounting;
  for (const bool compact : {false, true}) {
    const auto dir = scratch(compact ? "compact" : "plain");
    {
      db::StoreOptions o;
      o.compact_chunks = compact;
      db::Store store(dir / "store.sqlite", o);
      db::RunStart s;
      s.kind = longest->kind;
      s.channels = longest->channels;
      s.sample_rate_hz = longest->sample_rate_hz;
      s.started_ns = longest->started_ns;
      const auto run = store.begin_run(s);
      const double w0 = wall_s(), c0 = process_cpu_s();
      for (const auto& ch : chunks) {
        db::ChunkInput in;
        in.first_sample = ch.first_sample;
        in.t0_ns = ch.t0_ns;
        in.count = ch.count;
        in.data = ch.data;
        store.append_chunk(run.id, std::move(in));
      }
      store.flush();
      const double wall = wall_s() - w0, cpu = process_cpu_s() - c0;
      const double seconds = static_cast<double>(longest->sample_count) / longest->sample_rate_hz;
      const std::int64_t mid = chunks[chunks.size() / 2].t0_ns;
      const std::int64_t from = std::max<std::int64_t>(chunks.front().t0_ns, mid - 5'000'000'000);
      const std::int64_t to = from + std::int64_t{10'000'000'000} - 1;
      const ReadTimes t = time_reads(store, run.id, from, to);
      std::int64_t pages = 0;
      {
        db::sql::Connection c((dir / "store.sqlite").string(), true, 5000);
        auto st = c.prepare(
            "SELECT SUM(pgsize) FROM dbstat WHERE name IN ('sample_chunks', 'sqlite_autoindex_sample_chunks_1', "
            "'sample_chunks_time')");
        if (st->step()) pages = st->column_int(0);
      }
      accounting.push_back({compact ? "compact" : "float32", store.storage_status().used_bytes, pages});
      std::printf("| %s | %.0f ms | %.0f ms | **%.0fx** | %.1f / %.1f ms | %.1f / %.1f ms | %.1f / %.1f ms |\n",
                  compact ? "compact" : "float32", wall * 1e3, cpu * 1e3, seconds / cpu, t.raw_wall_ms, t.raw_cpu_ms,
                  t.decimated_wall_ms, t.decimated_cpu_ms, t.chunks_wall_ms, t.chunks_cpu_ms);
    }
    std::filesystem::remove_all(dir);
  }
  std::printf("\nbudget accounting against SQLite's pages (dbstat) of the chunk table and its indexes:\n\n");
  for (const auto& a : accounting)
    std::printf("- %s: accounted %lld B, pages %lld B (%.1f %% of the accounted)\n", a.store,
                static_cast<long long>(a.accounted), static_cast<long long>(a.pages),
                100.0 * static_cast<double>(a.pages) / static_cast<double>(a.accounted));
  return 0;
}
