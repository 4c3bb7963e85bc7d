// Storage budget and retention: eviction order, pins, summaries that plot, a recording that cannot
// fit, the free-space floor, record modes, compact and plain chunks answering alike, and the
// accounting against SQLite's own page counts.
#include "db/csv_export.hpp"
#include "db/errors.hpp"
#include "db/sqlite.hpp"
#include "db/store.hpp"
#include "sample_signals.hpp"
#include "temp_db.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <sstream>

namespace {

using db_test::bit_equal;
using db_test::chunk_of;
using db_test::kPeriodNs;
using db_test::kT0;
using db_test::make_rig_signal;
using db_test::make_signal;
using db_test::record;
using db_test::Signal;

constexpr std::int64_t kSecondNs = 1'000'000'000;

// Runs start a minute apart; each ends when its last sample was taken.
std::int64_t start_of(int i) { return kT0 + static_cast<std::int64_t>(i) * 60 * kSecondNs; }

std::int64_t record_ended(db::Store& store, const Signal& s, int i, std::int64_t chunk = 2000) {
  const auto id = record(store, s, chunk, "liftup", start_of(i));
  const auto n = static_cast<std::int64_t>(s.values[0].size());
  store.finish_run(id, "completed", nlohmann::json::object(), "", start_of(i) + (n - 1) * kPeriodNs);
  return id;
}

// Storage a run of this signal takes, measured in a store without a budget.
std::int64_t bytes_of_run(const db_test::TempDb& tmp, const Signal& s) {
  const auto path = tmp.path().parent_path() / "measure.sqlite";
  std::int64_t bytes = 0;
  {
    db::Store probe(path);
    bytes = probe.get_run(record_ended(probe, s, 0)).sample_bytes;
  }
  std::filesystem::remove(path);
  std::filesystem::remove(path.string() + "-wal");
  std::filesystem::remove(path.string() + "-shm");
  return bytes;
}

db::StoreOptions with_budget(std::int64_t budget) {
  db::StoreOptions o;
  o.budget_bytes = budget;
  return o;
}

std::vector<db::EventRecord> storage_events(db::Store& store, const std::string& action) {
  db::EventQuery q;
  q.kind = "storage";
  q.page_size = 1000;
  std::vector<db::EventRecord> out;
  for (auto& e : store.list_events(q).events)
    if (e.details.value("action", "") == action) out.push_back(e);
  std::reverse(out.begin(), out.end());  // oldest first
  return out;
}

// Every bucket of a summary answer holds exactly the min and max of the raw samples it covers.
void expect_summary_matches(const db::SampleSeries& s, const Signal& raw, std::int64_t t0) {
  ASSERT_TRUE(s.decimated);
  std::int64_t covered = 0;
  for (std::size_t b = 0; b < s.t_ns.size(); ++b) {
    const auto first = static_cast<std::size_t>((s.t_ns[b] - t0) / kPeriodNs);
    const auto n = static_cast<std::size_t>(s.bucket_count[b]);
    ASSERT_LE(first + n, raw.values[0].size());
    for (std::size_t c = 0; c < s.channels.size(); ++c) {
      const auto& v = raw.values[c];
      const auto [mn, mx] = std::minmax_element(v.begin() + static_cast<std::ptrdiff_t>(first),
                                                v.begin() + static_cast<std::ptrdiff_t>(first + n));
      ASSERT_EQ(s.min[c][b], *mn) << "bucket " << b << " channel " << c;
      ASSERT_EQ(s.max[c][b], *mx) << "bucket " << b << " channel " << c;
    }
    covered += s.bucket_count[b];
  }
  EXPECT_EQ(covered, static_cast<std::int64_t>(raw.values[0].size()));
}

TEST(Retention, BudgetEvictsTheOldestEndedRunsFirstAndLogsEachEviction) {
  db_test::TempDb tmp;
  std::vector<Signal> signals;
  for (unsigned i = 0; i < 5; ++i) signals.push_back(make_signal(4, 20'000, 10 + i));
  const std::int64_t one = bytes_of_run(tmp, signals[0]);
  const std::int64_t budget = one * 5 / 2;
  db::Store store(tmp.path(), with_budget(budget));
  std::vector<std::int64_t> ids;
  std::vector<std::int64_t> bytes;
  for (int i = 0; i < 5; ++i) {
    ids.push_back(record_ended(store, signals[static_cast<std::size_t>(i)], i));
    bytes.push_back(store.get_run(ids.back()).sample_bytes);
    EXPECT_LE(store.storage_status().used_bytes, budget) << "after run " << i;
  }
  // Two and a half runs fit: recording the 3rd, 4th and 5th evicted the 1st, 2nd and 3rd.
  const auto evictions = storage_events(store, "samples_evicted");
  ASSERT_EQ(evictions.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(evictions[i].run_id, ids[i]);
    EXPECT_EQ(evictions[i].details["bytes_freed"].get<std::int64_t>(), bytes[i]);
    EXPECT_EQ(evictions[i].details["samples"].get<std::int64_t>(), 20'000);
    const auto run = store.get_run(ids[i]);
    EXPECT_EQ(run.samples, "summary");
    EXPECT_EQ(run.sample_bytes, 0);
    EXPECT_EQ(run.storage["evicted"]["bytes"].get<std::int64_t>(), bytes[i]);
    EXPECT_EQ(run.status, "completed") << "the run record stays";
    EXPECT_TRUE(store.read_chunks(ids[i]).empty());
    // The whole run still plots from its summary, bucket for bucket exact.
    db::SampleQuery all;
    all.max_points = 100'000;
    const auto s = store.read_samples(ids[i], all);
    EXPECT_EQ(s.source, "summary");
    EXPECT_EQ(s.samples_in_range, 20'000);
    expect_summary_matches(s, signals[i], start_of(static_cast<int>(i)));
    // And at plot width too.
    db::SampleQuery plot;
    plot.max_points = 400;
    const auto p = store.read_samples(ids[i], plot);
    EXPECT_LE(p.t_ns.size(), 200u);
    EXPECT_EQ(p.min[0].front() <= p.max[0].front(), true);
    try {
      db::CsvExport csv(store, ids[i]);
      ADD_FAILURE() << "an evicted run exported";
    } catch (const db::Conflict& e) {
      EXPECT_NE(std::string(e.what()).find("evicted to stay within the storage budget"), std::string::npos) << e.what();
    }
  }
  for (std::size_t i = 3; i < 5; ++i) {
    const auto chunks = store.read_chunks(ids[i]);
    ASSERT_EQ(chunks.size(), 10u);
    for (std::size_t c = 0; c < 4; ++c)
      for (const auto& ch : chunks)
        for (std::int64_t k = 0; k < ch.count; ++k)
          ASSERT_EQ(ch.data[c * static_cast<std::size_t>(ch.count) + static_cast<std::size_t>(k)],
                    signals[i].values[c][static_cast<std::size_t>(ch.first_sample + k)]);
  }
  const auto status = store.storage_status();
  EXPECT_EQ(status.evicted_runs, 3);
  EXPECT_EQ(status.evicted_bytes, bytes[0] + bytes[1] + bytes[2]);
  EXPECT_EQ(status.used_bytes, bytes[3] + bytes[4]);
  EXPECT_GT(status.summary_bytes, 0);
  EXPECT_LT(status.summary_bytes, one) << "a summary is a small fraction of its run";
  EXPECT_EQ(store.integrity_check(), "ok");
}

TEST(Retention, StorageEventsAreAnnouncedOnceCommittedInTheOrderStored) {
  db_test::TempDb tmp;
  const Signal s = make_signal(4, 20'000, 5);
  const std::int64_t one = bytes_of_run(tmp, s);
  db::Store store(tmp.path(), with_budget(one * 5 / 2));
  const auto before = record_ended(store, s, 0);  // stored before the observer: never announced
  store.pin_run(before, "alice");
  std::mutex mutex;
  std::vector<db::EventRecord> seen;
  store.set_storage_event_observer([&](const db::EventRecord& e) {
    std::lock_guard lock(mutex);
    seen.push_back(e);
  });
  store.unpin_run(before, "bob");
  std::vector<std::int64_t> ids{before};
  for (int i = 1; i < 4; ++i) ids.push_back(record_ended(store, s, i));
  store.pin_run(ids[3], "alice");
  EXPECT_THROW(store.pin_run(ids[0], "alice"), db::Conflict) << "evicted: nothing to pin, nothing announced";
  store.log_event({"trip", "loop", std::nullopt, {{"cause", "test"}}, std::nullopt});
  store.flush();
  std::lock_guard lock(mutex);
  // Exactly the stored storage events after the observer was set, oldest first, as stored.
  db::EventQuery q;
  q.kind = "storage";
  q.page_size = 1000;
  auto stored = store.list_events(q).events;
  std::reverse(stored.begin(), stored.end());
  stored.erase(stored.begin());  // the pin before the observer
  ASSERT_EQ(seen.size(), stored.size());
  ASSERT_EQ(seen.size(), 4u) << "unpin, two evictions, pin";
  for (std::size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].id, stored[i].id);
    EXPECT_EQ(seen[i].t_ns, stored[i].t_ns);
    EXPECT_EQ(seen[i].actor, stored[i].actor);
    EXPECT_EQ(seen[i].run_id, stored[i].run_id);
    EXPECT_EQ(seen[i].details, stored[i].details);
  }
  EXPECT_EQ(seen[0].details["action"], "unpinned");
  EXPECT_EQ(seen[1].details["action"], "samples_evicted");
  EXPECT_EQ(seen[1].run_id, ids[0]);
  EXPECT_EQ(seen[2].details["action"], "samples_evicted");
  EXPECT_EQ(seen[2].run_id, ids[1]);
  EXPECT_EQ(seen[3].details["action"], "pinned");
  EXPECT_EQ(seen[3].actor, "alice");
  // An empty observer stops the calls.
  store.set_storage_event_observer({});
  store.unpin_run(ids[3], "bob");
  store.flush();
  EXPECT_EQ(seen.size(), 4u);
}

TEST(Retention, PinnedRunsAreNeverEvictedAndUnpinnedOnesGoOldestFirst) {
  db_test::TempDb tmp;
  const Signal s = make_signal(4, 20'000, 3);
  const std::int64_t one = bytes_of_run(tmp, s);
  db::Store store(tmp.path(), with_budget(one * 5 / 2));
  const auto r1 = record_ended(store, s, 0);
  const auto pinned = store.pin_run(r1, "alice");
  EXPECT_TRUE(pinned.pinned);
  EXPECT_EQ(store.pin_run(r1, "alice").pinned, true) << "idempotent";
  const auto r2 = record_ended(store, s, 1);
  const auto r3 = record_ended(store, s, 2);
  const auto r4 = record_ended(store, s, 3);
  EXPECT_EQ(store.get_run(r1).samples, "full");
  EXPECT_EQ(store.get_run(r2).samples, "summary");
  EXPECT_EQ(store.get_run(r3).samples, "summary");
  EXPECT_EQ(store.get_run(r4).samples, "full");
  EXPECT_EQ(store.storage_status().pinned_bytes, store.get_run(r1).sample_bytes);
  EXPECT_EQ(store.storage_status().pinned_runs, 1);
  // Pins and unpins are events; the second pin was none.
  EXPECT_EQ(storage_events(store, "pinned").size(), 1u);
  EXPECT_EQ(storage_events(store, "pinned")[0].actor, "alice");
  // Nothing to pin once evicted; unknown runs are 404s.
  EXPECT_THROW(store.pin_run(r2, "alice"), db::Conflict);
  EXPECT_THROW(store.pin_run(987654, "alice"), db::NotFound);
  EXPECT_THROW(store.pin_run(r4, ""), db::InvalidArgument);
  store.unpin_run(r1, "bob");
  EXPECT_EQ(storage_events(store, "unpinned").size(), 1u);
  const auto r5 = record_ended(store, s, 4);
  EXPECT_EQ(store.get_run(r1).samples, "summary") << "unpinned, it was the oldest";
  EXPECT_EQ(store.get_run(r4).samples, "full");
  EXPECT_EQ(store.get_run(r5).samples, "full");
  EXPECT_EQ(store.integrity_check(), "ok");
}

TEST(Retention, ARecordingThatCannotFitEndsAndSaysWhatHoldsTheSpace) {
  db_test::TempDb tmp;
  const Signal s = make_signal(4, 20'000, 5);
  const std::int64_t one = bytes_of_run(tmp, s);
  const std::int64_t budget = one * 3 / 2;
  db::Store store(tmp.path(), with_budget(budget));
  const auto keep = record_ended(store, s, 0);
  store.pin_run(keep, "alice");
  const auto run = store.begin_run(db_test::recording(4, "identification", start_of(1)));
  bool ended = false;
  std::int64_t first = 0;
  for (; first < 20'000 && !ended; first += 1000) {
    try {
      store.append_chunk(run.id, chunk_of(s, first, 1000, start_of(1) + first * kPeriodNs));
      store.flush();
    } catch (const db::StorageFull& e) {
      ended = true;
      const std::string what = e.what();
      EXPECT_NE(what.find("recording ended"), std::string::npos) << what;
      EXPECT_NE(what.find("pinned"), std::string::npos) << what;
    }
  }
  ASSERT_TRUE(ended) << "half a run of room, a whole run recorded";
  EXPECT_LE(store.storage_status().used_bytes, budget);
  ASSERT_TRUE(store.recording_stopped(run.id).has_value());
  const auto stops = storage_events(store, "recording_stopped");
  ASSERT_EQ(stops.size(), 1u);
  EXPECT_EQ(stops[0].run_id, run.id);
  const auto status = store.storage_status();
  ASSERT_TRUE(status.last_recording_stopped.is_object());
  EXPECT_EQ(status.last_recording_stopped["run_id"].get<std::int64_t>(), run.id);
  // The run itself goes on and ends normally; the samples that fitted read back exactly.
  const auto done = store.finish_run(run.id, "completed", {{"frf_points", 12}});
  EXPECT_EQ(done.status, "completed");
  EXPECT_TRUE(done.storage.contains("recording_stopped"));
  const std::int64_t at = done.storage["recording_stopped"]["at_sample"].get<std::int64_t>();
  EXPECT_EQ(done.sample_count, at);
  for (const auto& ch : store.read_chunks(run.id))
    for (std::int64_t k = 0; k < ch.count; ++k)
      ASSERT_EQ(ch.data[static_cast<std::size_t>(k)], s.values[0][static_cast<std::size_t>(ch.first_sample + k)]);
  EXPECT_EQ(store.get_run(keep).samples, "full") << "the pinned run is untouched";
  EXPECT_EQ(store.get_run(keep).sample_bytes, one);
  EXPECT_EQ(store.integrity_check(), "ok");
}

TEST(Retention, TheFreeSpaceFloorEvictsOnlyWhenTheFileWouldGrow) {
  db_test::TempDb tmp;
  const Signal s = make_signal(4, 20'000, 6);
  auto free_bytes = std::make_shared<std::atomic<std::int64_t>>(std::int64_t{1} << 40);
  db::StoreOptions o;
  o.free_floor_bytes = std::int64_t{1} << 30;
  o.free_space_probe = [free_bytes]() -> std::optional<std::int64_t> { return free_bytes->load(); };
  db::Store store(tmp.path(), o);
  const auto r1 = record_ended(store, s, 0);
  const auto r2 = record_ended(store, s, 1);
  const auto file_pages = [&] {
    db::sql::Connection c(tmp.path().string(), true, 1000);
    auto st = c.prepare("PRAGMA page_count");
    st->step();
    return st->column_int(0);
  };
  const auto pages_before = file_pages();
  // The disk is now at the floor: the file may not grow, but it may reuse its free pages. A run
  // of half the length fits in the pages r1's samples free.
  free_bytes->store(o.free_floor_bytes);
  const Signal half = make_signal(4, 10'000, 7);
  const auto r3 = record_ended(store, half, 2);
  EXPECT_EQ(file_pages(), pages_before) << "the file did not grow";
  EXPECT_EQ(store.get_run(r1).samples, "summary") << "evicted so r3 could reuse its pages";
  EXPECT_EQ(store.get_run(r2).samples, "full") << "r1's pages were enough for r3";
  EXPECT_EQ(store.get_run(r3).samples, "full");
  const auto evictions = storage_events(store, "samples_evicted");
  ASSERT_EQ(evictions.size(), 1u);
  EXPECT_EQ(evictions[0].run_id, r1);
  EXPECT_EQ(store.integrity_check(), "ok");
}

TEST(Retention, DecimatedRecordingKeepsExactMinMaxOfEveryTwentySamples) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const Signal s = make_rig_signal(10'000, 8);
  const auto id = record(store, s, 2000, "identification", kT0, "decimated");
  store.finish_run(id, "completed");
  const auto run = store.get_run(id);
  EXPECT_EQ(run.record_mode, "decimated");
  EXPECT_EQ(run.samples, "decimated");
  EXPECT_EQ(run.chunk_count, 0);
  EXPECT_GT(run.sample_bytes, 0) << "a decimated recording counts toward the budget";
  db::SampleQuery all;
  all.max_points = 100'000;
  const auto series = store.read_samples(id, all);
  EXPECT_EQ(series.source, "decimated");
  ASSERT_EQ(series.t_ns.size(), 500u);
  for (const auto n : series.bucket_count) EXPECT_EQ(n, db::kDecimatedBucketSamples);
  expect_summary_matches(series, s, kT0);
  EXPECT_THROW(db::CsvExport(store, id), db::Conflict);
  // Evicted (here: deleted), it becomes the permanent summary and still plots.
  store.delete_samples(id, "op");
  const auto summary = store.read_samples(id, all);
  EXPECT_EQ(summary.source, "summary");
  expect_summary_matches(summary, s, kT0);
  EXPECT_EQ(store.get_run(id).sample_bytes, 0);
  EXPECT_EQ(store.storage_status().used_bytes, 0);
}

TEST(Retention, RecordModeNoneStoresNoSamples) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const Signal s = make_signal(3, 4000, 9);
  const auto id = record(store, s, 2000, "identification", kT0, "none");
  store.finish_run(id, "completed", {{"frf_points", 3}});
  const auto run = store.get_run(id);
  EXPECT_EQ(run.samples, "none");
  EXPECT_EQ(run.chunk_count, 0);
  EXPECT_EQ(run.sample_bytes, 0);
  EXPECT_THROW(store.pin_run(id, "alice"), db::Conflict);
  db::RunStart bad = db_test::recording(3);
  bad.record_mode = "sometimes";
  try {
    store.begin_run(bad);
    ADD_FAILURE();
  } catch (const db::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("record_mode"), std::string::npos);
  }
}

TEST(Retention, CompactAndPlainChunksAnswerEveryReadBitForBit) {
  db_test::TempDb tmp;
  const Signal s = make_rig_signal(12'345, 11);
  db::StoreOptions plain;
  plain.compact_chunks = false;
  const auto plain_path = tmp.path().parent_path() / "plain.sqlite";
  db::Store a(tmp.path());
  db::Store b(plain_path, plain);
  const auto ia = record(a, s, 2000);
  const auto ib = record(b, s, 2000);
  EXPECT_LT(a.get_run(ia).sample_bytes * 2, b.get_run(ib).sample_bytes) << "compact is smaller";
  const auto ca = a.read_chunks(ia), cb = b.read_chunks(ib);
  ASSERT_EQ(ca.size(), cb.size());
  for (std::size_t i = 0; i < ca.size(); ++i) {
    EXPECT_TRUE(bit_equal(ca[i].data, cb[i].data)) << "chunk " << i;
    EXPECT_TRUE(bit_equal(ca[i].min, cb[i].min));
  }
  for (const int max_points : {2, 500, 100'000}) {
    for (const auto& window : std::vector<std::pair<std::int64_t, std::int64_t>>{
             {kT0, kT0 + 12'344 * kPeriodNs}, {kT0 + 1999 * kPeriodNs, kT0 + 4100 * kPeriodNs}}) {
      db::SampleQuery q;
      q.max_points = max_points;
      q.from_ns = window.first;
      q.to_ns = window.second;
      q.channels = {"ch2", "ch0"};
      const auto ra = a.read_samples(ia, q), rb = b.read_samples(ib, q);
      ASSERT_EQ(ra.decimated, rb.decimated);
      ASSERT_EQ(ra.t_ns, rb.t_ns);
      for (std::size_t c = 0; c < 2; ++c) {
        if (ra.decimated) {
          EXPECT_TRUE(bit_equal(ra.min[c], rb.min[c]));
          EXPECT_TRUE(bit_equal(ra.max[c], rb.max[c]));
        } else {
          EXPECT_TRUE(bit_equal(ra.values[c], rb.values[c]));
        }
      }
    }
  }
  std::ostringstream csv_a, csv_b;
  a.export_csv(ia, csv_a);
  b.export_csv(ib, csv_b);
  EXPECT_EQ(csv_a.str(), csv_b.str());
  // The plain store wrote today's layout: exactly count x channels x 4 bytes per chunk.
  db::sql::Connection raw(plain_path.string(), true, 1000);
  auto st = raw.prepare("SELECT COUNT(*) FROM sample_chunks WHERE length(data) <> sample_count * 5 * 4");
  st->step();
  EXPECT_EQ(st->column_int(0), 0);
}

TEST(Retention, AccountedBytesBoundTheChunkPagesSqliteUses) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  for (int i = 0; i < 6; ++i) record_ended(store, make_rig_signal(40'000, 20 + static_cast<unsigned>(i)), i);
  const auto used = store.storage_status().used_bytes;
  db::sql::Connection c(tmp.path().string(), true, 1000);
  auto st = c.prepare(
      "SELECT SUM(pgsize), COUNT(*) FROM dbstat WHERE name IN ('sample_chunks', "
      "'sqlite_autoindex_sample_chunks_1', 'sample_chunks_time')");
  ASSERT_TRUE(st->step());
  const std::int64_t pages = st->column_int(0);
  // SQLite's pages of the chunk table and its indexes never exceed what the budget counts, but for
  // the interior pages of the three b-trees (a root page each once a tree has two leaves: a
  // constant, far less than a chunk, which the per-row accounting leaves out), and the accounting
  // over-counts by at most 15 %.
  constexpr std::int64_t kTreeRoots = 3 * 4096;
  EXPECT_LE(pages, used + kTreeRoots) << "accounted " << used << ", pages " << pages;
  EXPECT_GE(pages, used * 85 / 100) << "accounted " << used << ", pages " << pages;
}

TEST(Retention, ASummaryOfManyChunksComesFromTheirMinMaxAlone) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  // 2100 chunks of 10 samples: coarser than a chunk, the summary merges chunk min/max pairs.
  const Signal s = make_signal(2, 21'000, 12);
  const auto id = record(store, s, 10);
  store.finish_run(id, "completed");
  store.delete_samples(id, "op");
  db::SampleQuery all;
  all.max_points = 100'000;
  const auto series = store.read_samples(id, all);
  EXPECT_EQ(series.source, "summary");
  EXPECT_LE(series.t_ns.size(), 2048u);
  EXPECT_GE(series.t_ns.size(), 1000u);
  expect_summary_matches(series, s, kT0);
}

TEST(Retention, ACaptureThatCannotFitKeepsItsSummary) {
  db_test::TempDb tmp;
  const Signal s = make_signal(4, 20'000, 13);
  const std::int64_t one = bytes_of_run(tmp, s);
  db::Store store(tmp.path(), with_budget(one / 2));
  db::CaptureInput in;
  in.kind = "trip";
  in.trigger_ns = kT0 + 500'000'000;
  in.cause = "clearance x_D > 0.25 mm";
  in.actor = "loop";
  in.software_version = "test";
  in.channels = db_test::recording(4).channels;
  in.sample_rate_hz = db_test::kRate;
  in.t0_ns = kT0;
  in.count = 20'000;
  for (const auto& v : s.values) in.data.insert(in.data.end(), v.begin(), v.end());
  const auto r = store.store_capture(in);
  const auto run = store.get_run(r.run_id);
  EXPECT_EQ(run.samples, "summary");
  EXPECT_EQ(run.chunk_count, 0);
  EXPECT_TRUE(run.storage.contains("recording_stopped"));
  db::SampleQuery all;
  all.max_points = 100'000;
  expect_summary_matches(store.read_samples(r.run_id, all), s, kT0);
  EXPECT_EQ(store.list_events({}).events.size() >= 2, true) << "the trip event and the storage event";
}

}  // namespace
