#include "db/csv_export.hpp"
#include "db/errors.hpp"
#include "db/sqlite.hpp"
#include "db/store.hpp"
#include "sample_signals.hpp"
#include "temp_db.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <set>
#include <sstream>

namespace {

using nlohmann::json;
using db_test::bit_equal;
using db_test::chunk_of;
using db_test::kPeriodNs;
using db_test::kRate;
using db_test::kT0;
using db_test::make_signal;
using db_test::record;
using db_test::recording;
using db_test::Signal;

TEST(Runs, RecordFinishAndReadBackBitExact) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const Signal s = make_signal(4, 10'000, 1);
  const auto id = record(store, s, 1000);
  auto run = store.get_run(id);
  EXPECT_EQ(run.status, "running");
  EXPECT_EQ(run.sample_count, 10'000);
  EXPECT_EQ(run.chunk_count, 10);
  ASSERT_EQ(run.channels.size(), 4u);
  EXPECT_EQ(run.channels[1].unit, "A");
  EXPECT_DOUBLE_EQ(run.sample_rate_hz, kRate);

  const auto chunks = store.read_chunks(id);
  ASSERT_EQ(chunks.size(), 10u);
  for (const auto& c : chunks) {
    const auto expected = chunk_of(s, c.first_sample, c.count, kT0 + c.first_sample * kPeriodNs);
    EXPECT_TRUE(bit_equal(c.data, expected.data)) << "chunk at " << c.first_sample;
    EXPECT_EQ(c.t0_ns, expected.t0_ns);
    for (std::size_t ch = 0; ch < 4; ++ch) {
      const auto* p = s.values[ch].data() + c.first_sample;
      EXPECT_EQ(c.min[ch], *std::min_element(p, p + c.count));
      EXPECT_EQ(c.max[ch], *std::max_element(p, p + c.count));
    }
  }
  EXPECT_EQ(store.read_chunks(id, 2500, 1000).size(), 2u);  // overlaps chunks 2 and 3

  run = store.finish_run(id, "completed", {{"max_clearance_m", 1.2e-5}}, "", kT0 + 10'000 * kPeriodNs);
  EXPECT_EQ(run.status, "completed");
  EXPECT_EQ(run.ended_ns, kT0 + 10'000 * kPeriodNs);
  EXPECT_DOUBLE_EQ(run.metrics["max_clearance_m"].get<double>(), 1.2e-5);
  store.update_run_metrics(id, {{"overruns", 0}});
  EXPECT_EQ(store.get_run(id).metrics.size(), 2u);
  EXPECT_THROW(store.finish_run(id, "failed"), db::Conflict);
  EXPECT_THROW(store.append_chunk(id, chunk_of(s, 0, 10, kT0 + 20'000 * kPeriodNs)), db::Conflict);
}

TEST(Runs, RawRangeQueryReturnsExactSamplesAndTimes) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const Signal s = make_signal(3, 6000, 2);
  const auto id = record(store, s, 1500);
  db::SampleQuery q;
  q.channels = {"ch2", "ch0"};
  q.from_ns = kT0 + 1400 * kPeriodNs + 1;  // just after sample 1400: first is 1401
  q.to_ns = kT0 + 3100 * kPeriodNs;        // inclusive: last is 3100
  q.max_points = 5000;
  const auto r = store.read_samples(id, q);
  EXPECT_FALSE(r.decimated);
  ASSERT_EQ(r.samples_in_range, 1700);
  ASSERT_EQ(r.t_ns.size(), 1700u);
  ASSERT_EQ(r.channels.size(), 2u);
  EXPECT_EQ(r.channels[0].name, "ch2");
  for (std::size_t k = 0; k < r.t_ns.size(); ++k) {
    const std::size_t n = 1401 + k;
    ASSERT_EQ(r.t_ns[k], kT0 + static_cast<std::int64_t>(n) * kPeriodNs);
    ASSERT_EQ(r.values[0][k], s.values[2][n]);
    ASSERT_EQ(r.values[1][k], s.values[0][n]);
  }
  q.channels = {"nope"};
  try {
    store.read_samples(id, q);
    FAIL();
  } catch (const db::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("'nope'"), std::string::npos) << e.what();
  }
  q.channels = {};
  q.max_points = 1;
  EXPECT_THROW(store.read_samples(id, q), db::InvalidArgument);
  q.max_points = 100;
  q.from_ns = kT0 + 10;
  q.to_ns = kT0;
  EXPECT_THROW(store.read_samples(id, q), db::InvalidArgument);
  EXPECT_THROW(store.read_samples(999, db::SampleQuery{}), db::NotFound);
}

// Reference: bucket b covers [from + b*w, from + (b+1)*w) with w = ceil((to-from+1)/B).
void check_decimation_against_brute_force(db::Store& store, std::int64_t id, const Signal& s,
                                          std::int64_t from, std::int64_t to, int max_points,
                                          std::size_t channel) {
  db::SampleQuery q;
  q.channels = {"ch" + std::to_string(channel)};
  q.from_ns = from;
  q.to_ns = to;
  q.max_points = max_points;
  const auto r = store.read_samples(id, q);
  ASSERT_TRUE(r.decimated);
  const std::int64_t buckets = max_points / 2;
  const std::int64_t w = (to - from + 1 + buckets - 1) / buckets;
  EXPECT_EQ(r.bucket_ns, w);
  std::vector<float> lo(static_cast<std::size_t>(buckets), std::numeric_limits<float>::max());
  std::vector<float> hi(static_cast<std::size_t>(buckets), std::numeric_limits<float>::lowest());
  std::vector<std::int64_t> count(static_cast<std::size_t>(buckets), 0);
  std::int64_t in_range = 0;
  for (std::size_t n = 0; n < s.values[channel].size(); ++n) {
    const std::int64_t t = kT0 + static_cast<std::int64_t>(n) * kPeriodNs;
    if (t < from || t > to) continue;
    ++in_range;
    const auto b = static_cast<std::size_t>((t - from) / w);
    lo[b] = std::min(lo[b], s.values[channel][n]);
    hi[b] = std::max(hi[b], s.values[channel][n]);
    ++count[b];
  }
  EXPECT_EQ(r.samples_in_range, in_range);
  std::size_t j = 0;
  for (std::size_t b = 0; b < count.size(); ++b) {
    if (count[b] == 0) continue;
    ASSERT_LT(j, r.t_ns.size());
    EXPECT_EQ(r.t_ns[j], from + static_cast<std::int64_t>(b) * w);
    EXPECT_EQ(r.bucket_count[j], count[b]);
    EXPECT_EQ(r.min[0][j], lo[b]) << "bucket " << b;
    EXPECT_EQ(r.max[0][j], hi[b]) << "bucket " << b;
    ++j;
  }
  EXPECT_EQ(j, r.t_ns.size());
}

TEST(Runs, MinMaxDecimationMatchesBruteForceAndKeepsSpikes) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  Signal s = make_signal(2, 120'000, 3);  // 6 s at 20 kHz
  s.values[1][77'777] = 5e-3f;            // a one-sample spike, 50x the signal
  s.values[1][3] = -7e-3f;
  const auto id = record(store, s, 2000);  // 100 ms chunks
  const std::int64_t end = kT0 + 119'999 * kPeriodNs;
  // Coarse: many whole chunks per bucket (answered from the min/max columns).
  check_decimation_against_brute_force(store, id, s, kT0, end, 20, 1);
  // Buckets that cut chunks, and a range that starts and ends mid-chunk.
  check_decimation_against_brute_force(store, id, s, kT0, end, 2000, 1);
  check_decimation_against_brute_force(store, id, s, kT0 + 12'345 * kPeriodNs + 7,
                                       kT0 + 98'765 * kPeriodNs, 333, 1);
  check_decimation_against_brute_force(store, id, s, kT0, end, 2000, 0);

  // The spikes survive any decimation.
  for (int points : {2, 10, 100, 1000, 10000}) {
    db::SampleQuery q;
    q.channels = {"ch1"};
    q.max_points = points;
    const auto r = store.read_samples(id, q);
    ASSERT_TRUE(r.decimated);
    EXPECT_EQ(*std::max_element(r.max[0].begin(), r.max[0].end()), 5e-3f) << points;
    EXPECT_EQ(*std::min_element(r.min[0].begin(), r.min[0].end()), -7e-3f) << points;
    EXPECT_LE(static_cast<int>(r.t_ns.size()) * 2, points);
    EXPECT_EQ(r.samples_in_range, 120'000);
  }
}

TEST(Runs, GapsInARecordingStayEmpty) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const Signal s = make_signal(1, 4000, 4);
  const auto run = store.begin_run(recording(1));
  store.append_chunk(run.id, chunk_of(s, 0, 1000, kT0));
  // Telemetry dropped: the next chunk starts 1 s later, sample indexes continue after a gap.
  store.append_chunk(run.id, chunk_of(s, 3000, 1000, kT0 + 1'000'000'000));
  store.flush();
  db::SampleQuery q;
  q.max_points = 100;  // 50 buckets of ~21 ms over ~1.05 s
  const auto r = store.read_samples(run.id, q);
  ASSERT_TRUE(r.decimated);
  EXPECT_EQ(r.samples_in_range, 2000);
  EXPECT_LT(r.t_ns.size(), 10u);  // only the buckets with data
  std::int64_t total = 0;
  for (auto c : r.bucket_count) total += c;
  EXPECT_EQ(total, 2000);
}

TEST(Runs, BadChunksAreRefusedAndNothingIsWritten) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const Signal s = make_signal(3, 3000, 5);
  const auto run = store.begin_run(recording(3));
  store.append_chunk(run.id, chunk_of(s, 0, 1000, kT0));

  auto wrong_size = chunk_of(s, 1000, 1000, kT0 + 1000 * kPeriodNs);
  wrong_size.data.pop_back();
  try {
    store.append_chunk(run.id, wrong_size);
    FAIL();
  } catch (const db::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("1000 * 3 = 3000"), std::string::npos) << e.what();
  }
  auto nan = chunk_of(s, 1000, 1000, kT0 + 1000 * kPeriodNs);
  nan.data[2 * 1000 + 17] = std::numeric_limits<float>::quiet_NaN();
  try {
    store.append_chunk(run.id, nan);
    FAIL();
  } catch (const db::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("channel 2 sample 17"), std::string::npos) << e.what();
  }
  EXPECT_THROW(store.append_chunk(run.id, chunk_of(s, 500, 1000, kT0 + 5000 * kPeriodNs)),
               db::InvalidArgument);  // overlaps samples 500..999
  EXPECT_THROW(store.append_chunk(run.id, chunk_of(s, 1000, 1000, kT0 + 10)),
               db::InvalidArgument);  // goes back in time
  auto empty = chunk_of(s, 1000, 1, kT0 + 1000 * kPeriodNs);
  empty.count = 0;
  empty.data.clear();
  EXPECT_THROW(store.append_chunk(run.id, empty), db::InvalidArgument);
  EXPECT_THROW(store.append_chunk(4242, chunk_of(s, 0, 10, kT0)), db::NotFound);
  store.flush();
  EXPECT_EQ(store.get_run(run.id).chunk_count, 1);
  // The run is still healthy: the next good chunk goes in.
  store.append_chunk(run.id, chunk_of(s, 1000, 1000, kT0 + 1000 * kPeriodNs));
  store.flush();
  EXPECT_EQ(store.get_run(run.id).sample_count, 2000);
  EXPECT_EQ(store.writer_stats().async_failures, 0u);
}

TEST(Runs, BadRunHeadersNameTheField) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const auto message = [&](const db::RunStart& s) {
    try {
      store.begin_run(s);
    } catch (const db::InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto s = recording(2);
  s.kind = "party";
  EXPECT_NE(message(s).find("kind 'party'"), std::string::npos) << message(s);
  s = recording(2);
  s.channels[1].name = "x D";
  EXPECT_NE(message(s).find("channels[1].name 'x D'"), std::string::npos) << message(s);
  s = recording(2);
  s.channels[1].name = "ch0";
  EXPECT_NE(message(s).find("duplicate"), std::string::npos) << message(s);
  s = recording(2);
  s.sample_rate_hz = 0.0;
  EXPECT_NE(message(s).find("sample_rate_hz"), std::string::npos) << message(s);
  s = recording(2);
  s.gain_set_id = 77;
  EXPECT_NE(message(s).find("gain_set_id 77"), std::string::npos) << message(s);
  s = recording(2);
  s.config = json::array();
  EXPECT_NE(message(s).find("config"), std::string::npos) << message(s);
  EXPECT_TRUE(store.list_runs({}).runs.empty());
  EXPECT_THROW(store.finish_run(1, "completed"), db::NotFound);
  const auto run = store.begin_run(recording(1));
  EXPECT_THROW(store.finish_run(run.id, "running"), db::InvalidArgument);
  EXPECT_THROW(store.finish_run(run.id, "done"), db::InvalidArgument);
}

TEST(Runs, ListFiltersAndPaginatesWithoutGapsOrRepeats) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const char* kinds[] = {"liftup", "liftup_sim", "identification"};
  for (int i = 0; i < 25; ++i) {
    db::RunStart s;
    s.kind = kinds[i % 3];
    const auto r = store.begin_run(s);
    if (i % 2 == 0) store.finish_run(r.id, "completed");
  }
  std::set<std::int64_t> seen;
  std::string token;
  std::vector<std::size_t> page_sizes;
  std::int64_t last = INT64_MAX;
  do {
    db::RunQuery q;
    q.page_size = 10;
    q.page_token = token;
    const auto page = store.list_runs(q);
    page_sizes.push_back(page.runs.size());
    for (const auto& r : page.runs) {
      EXPECT_LT(r.id, last);
      last = r.id;
      EXPECT_TRUE(seen.insert(r.id).second);
    }
    token = page.next_page_token;
  } while (!token.empty());
  EXPECT_EQ(page_sizes, (std::vector<std::size_t>{10, 10, 5}));
  EXPECT_EQ(seen.size(), 25u);

  db::RunQuery q;
  q.kind = "liftup_sim";
  q.status = "completed";
  q.page_size = 1000;
  const auto filtered = store.list_runs(q);
  // i % 3 == 1 and i even: i = 4, 10, 16, 22
  EXPECT_EQ(filtered.runs.size(), 4u);
  for (const auto& r : filtered.runs) {
    EXPECT_EQ(r.kind, "liftup_sim");
    EXPECT_EQ(r.status, "completed");
  }
  EXPECT_TRUE(filtered.next_page_token.empty());
  q = {};
  q.page_token = "garbage";
  EXPECT_THROW(store.list_runs(q), db::InvalidArgument);
  q = {};
  q.page_size = db::kMaxPageSize + 1;
  EXPECT_THROW(store.list_runs(q), db::InvalidArgument);
  q = {};
  q.status = "sleeping";
  EXPECT_THROW(store.list_runs(q), db::InvalidArgument);
}

TEST(Runs, CsvExportStreamsEverySampleExactly) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const Signal s = make_signal(2, 2500, 6);
  const auto id = record(store, s, 1000);
  std::ostringstream out;
  EXPECT_EQ(store.export_csv(id, out), 2500);
  std::istringstream in(out.str());
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "sample,t_ns,ch0 [m],ch1 [A]");
  std::size_t n = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) f.push_back(cell);
    ASSERT_EQ(f.size(), 4u) << line;
    EXPECT_EQ(std::stoll(f[0]), static_cast<long long>(n));
    EXPECT_EQ(std::stoll(f[1]), kT0 + static_cast<std::int64_t>(n) * kPeriodNs);
    for (std::size_t c = 0; c < 2; ++c) {
      float v = 0;
      std::from_chars(f[2 + c].data(), f[2 + c].data() + f[2 + c].size(), v);
      ASSERT_EQ(v, s.values[c][n]) << "row " << n;  // shortest round-trip form is exact
    }
    ++n;
  }
  EXPECT_EQ(n, 2500u);
  std::ostringstream one;
  store.export_csv(id, one, {"ch1"});
  EXPECT_EQ(one.str().substr(0, one.str().find('\n')), "sample,t_ns,ch1 [A]");
  EXPECT_THROW(store.export_csv(id, one, {"ch9"}), db::InvalidArgument);
}

// The cursor behind the streamed HTTP export: header first, then exactly one stored chunk per
// piece (so memory is bounded by a chunk), the same text as export_csv, and a run still recording
// exports the chunks that are stored when the cursor reaches them.
TEST(Runs, CsvExportCursorYieldsOneChunkPerPiece) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const Signal s = make_signal(3, 4000, 9);
  const auto run = store.begin_run(recording(3));
  store.append_chunk(run.id, chunk_of(s, 0, 1000, kT0));
  store.append_chunk(run.id, chunk_of(s, 1000, 1000, kT0 + 1000 * kPeriodNs));
  store.flush();
  db::CsvExport cursor(store, run.id);
  std::string piece, all;
  ASSERT_TRUE(cursor.next(piece));
  EXPECT_EQ(piece, "sample,t_ns,ch0 [m],ch1 [A],ch2 [m]\n");
  all += piece;
  std::vector<std::size_t> rows_per_piece;
  auto count_rows = [](const std::string& text) {
    return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
  };
  ASSERT_TRUE(cursor.next(piece));
  rows_per_piece.push_back(count_rows(piece));
  all += piece;
  // Appended while the export is under way: the cursor picks it up (chunks are append-only).
  store.append_chunk(run.id, chunk_of(s, 2000, 2000, kT0 + 2000 * kPeriodNs));
  store.flush();
  while (cursor.next(piece)) {
    rows_per_piece.push_back(count_rows(piece));
    all += piece;
  }
  EXPECT_TRUE(piece.empty());
  EXPECT_FALSE(cursor.next(piece));  // stays finished
  EXPECT_EQ(rows_per_piece, (std::vector<std::size_t>{1000, 1000, 2000}));
  EXPECT_EQ(cursor.rows_written(), 4000);
  std::ostringstream whole;
  EXPECT_EQ(store.export_csv(run.id, whole), 4000);
  EXPECT_EQ(all, whole.str());
  // Row 2500 comes from the chunk appended mid-export, value for value.
  const auto row_start = all.find("\n2500,") + 1;
  const std::string row = all.substr(row_start, all.find('\n', row_start) - row_start);
  std::vector<std::string> f;
  std::stringstream ls(row);
  for (std::string cell; std::getline(ls, cell, ',');) f.push_back(cell);
  ASSERT_EQ(f.size(), 5u);
  EXPECT_EQ(std::stoll(f[1]), kT0 + 2500 * kPeriodNs);
  for (std::size_t c = 0; c < 3; ++c) {
    float v = 0;
    std::from_chars(f[2 + c].data(), f[2 + c].data() + f[2 + c].size(), v);
    EXPECT_EQ(v, s.values[c][2500]);
  }
  EXPECT_THROW(db::CsvExport(store, run.id, {"ch1", "nope"}), db::InvalidArgument);
  EXPECT_THROW(db::CsvExport(store, 9999), db::NotFound);
}

TEST(Runs, CaptureIsItsOwnRunWithEventAndTouchdownCount) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const auto liftup = store.begin_run(recording(0, "liftup"));
  const Signal s = make_signal(3, 9000, 7);  // 450 ms pre/post-trigger ring
  db::CaptureInput c;
  c.kind = "touchdown";
  c.trigger_ns = kT0 + 6000 * kPeriodNs;
  c.cause = "clearance x_D 0.26 mm > 0.25 mm";
  c.actor = "loop";
  c.parent_run_id = liftup.id;
  c.software_version = "test";
  c.channels = recording(3).channels;
  c.sample_rate_hz = kRate;
  c.t0_ns = kT0;
  c.count = 9000;
  for (const auto& ch : s.values) c.data.insert(c.data.end(), ch.begin(), ch.end());
  const auto r1 = store.store_capture(c);
  EXPECT_EQ(r1.touchdown_count, 1);
  const auto run = store.get_run(r1.run_id);
  EXPECT_EQ(run.kind, "touchdown");
  EXPECT_EQ(run.status, "completed");
  EXPECT_EQ(run.parent_run_id, liftup.id);
  EXPECT_EQ(run.sample_count, 9000);
  EXPECT_EQ(run.chunk_count, 5);  // 100 ms = 2000 samples per chunk
  EXPECT_EQ(run.ended_ns, kT0 + 8999 * kPeriodNs);
  db::SampleQuery q;
  q.max_points = 100'000;
  const auto back = store.read_samples(r1.run_id, q);
  for (std::size_t ch = 0; ch < 3; ++ch) EXPECT_TRUE(bit_equal(back.values[ch], s.values[ch]));
  db::EventQuery eq;
  eq.kind = "touchdown";
  const auto events = store.list_events(eq);
  ASSERT_EQ(events.events.size(), 1u);
  EXPECT_EQ(events.events[0].run_id, r1.run_id);
  EXPECT_EQ(events.events[0].details["cause"], c.cause);
  EXPECT_EQ(events.events[0].t_ns, c.trigger_ns);

  c.kind = "trip";
  EXPECT_EQ(store.store_capture(c).touchdown_count, 1);  // a trip is not a touchdown
  c.kind = "touchdown";
  EXPECT_EQ(store.store_capture(c).touchdown_count, 2);
  EXPECT_EQ(store.touchdown_count(), 2);
  c.data.resize(100);
  EXPECT_THROW(store.store_capture(c), db::InvalidArgument);
  c.kind = "liftup";
  EXPECT_THROW(store.store_capture(c), db::InvalidArgument);
  EXPECT_EQ(store.touchdown_count(), 2);
}

TEST(Frf, PointsOfIdentificationRunsSortedByFrequency) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const auto ident = store.begin_run(recording(0, "identification"));
  const auto other = store.begin_run(recording(0, "liftup"));
  const auto point = [](double f) {
    db::FrfPoint p;
    p.frequency_hz = f;
    p.response = {{"re", {{1.0, 0.5}, {0.25, 2.0}}}, {"im", {{-1.0, 0.0}, {0.1, -0.2}}}};
    p.coherence = {{0.99, 0.5}, {0.7, 0.98}};
    p.snr_db = 31.5;
    return p;
  };
  store.add_frf_points(ident.id, {point(200.0), point(10.0)});
  store.add_frf_points(ident.id, {point(55.5)});
  const auto pts = store.list_frf_points(ident.id);
  ASSERT_EQ(pts.size(), 3u);
  EXPECT_DOUBLE_EQ(pts[0].frequency_hz, 10.0);
  EXPECT_DOUBLE_EQ(pts[1].frequency_hz, 55.5);
  EXPECT_DOUBLE_EQ(pts[2].response["im"][1][1].get<double>(), -0.2);
  EXPECT_THROW(store.add_frf_points(ident.id, {point(10.0)}), db::Conflict);
  EXPECT_THROW(store.add_frf_points(other.id, {point(1.0)}), db::Conflict);
  EXPECT_THROW(store.add_frf_points(ident.id, {point(-1.0)}), db::InvalidArgument);
  auto bad = point(3.0);
  bad.coherence = {{1.5, 0.5}, {0.7, 0.98}};
  EXPECT_THROW(store.add_frf_points(ident.id, {bad}), db::InvalidArgument);
  bad = point(3.0);
  bad.response["im"] = {{1.0}};
  EXPECT_THROW(store.add_frf_points(ident.id, {bad}), db::InvalidArgument);
  EXPECT_THROW(store.add_frf_points(ident.id, {point(4.0), point(4.0)}), db::InvalidArgument);
  EXPECT_EQ(store.list_frf_points(ident.id).size(), 3u);
  EXPECT_THROW(store.list_frf_points(999), db::NotFound);
}

}  // namespace

TEST(Runs, DeletingSamplesFreesPagesAndKeepsTheRunRecord) {
  db_test::TempDb tmp;
  db::Store store(tmp.path());
  const Signal s = make_signal(4, 40'000, 3);
  const auto id = record(store, s, 2000);
  EXPECT_THROW(store.delete_samples(id, "op"), db::Conflict) << "still recording";
  EXPECT_EQ(store.get_run(id).sample_count, 40'000);
  store.finish_run(id, "completed", {{"max_clearance_m", 1.2e-5}}, "", kT0 + 40'000 * kPeriodNs);
  const auto other = record(store, make_signal(4, 4'000, 4), 2000);  // another run's samples stay

  auto free_pages = [&] {
    db::sql::Connection c(tmp.path().string(), true, 1000);
    auto st = c.prepare("PRAGMA freelist_count");
    st->step();
    return static_cast<std::int64_t>(st->column_int(0));
  };
  const auto free_before = free_pages();
  const std::int64_t stored = store.get_run(id).sample_bytes;
  EXPECT_EQ(store.delete_samples(id, "op"), 40'000);
  const auto run = store.get_run(id);
  EXPECT_EQ(run.status, "completed");
  EXPECT_EQ(run.sample_count, 0);
  EXPECT_EQ(run.chunk_count, 0);
  EXPECT_DOUBLE_EQ(run.metrics["max_clearance_m"].get<double>(), 1.2e-5) << "metrics kept";
  EXPECT_EQ(run.metrics["samples_deleted"]["samples"].get<std::int64_t>(), 40'000);
  EXPECT_EQ(run.metrics["samples_deleted"]["chunks"].get<std::int64_t>(), 20);
  EXPECT_EQ(run.metrics["samples_deleted"]["by"].get<std::string>(), "op");
  EXPECT_EQ(run.channels.size(), 4u) << "the channel list stays: the run says what it had";
  EXPECT_TRUE(store.read_chunks(id).empty());
  EXPECT_EQ(run.samples, "summary");
  EXPECT_EQ(run.storage["deleted"]["by"].get<std::string>(), "op");
  const auto summary = store.read_samples(id, {});
  EXPECT_EQ(summary.source, "summary") << "the run still plots, from its min/max summary";
  EXPECT_EQ(summary.samples_in_range, 40'000);
  // What the run's chunks took (by the store's page accounting) became free pages, but for the
  // few the summary took and the accounting's margin (at most 15 %).
  EXPECT_GE((free_pages() - free_before) * 4096, stored * 80 / 100);
  EXPECT_EQ(store.get_run(other).sample_count, 4'000);
  EXPECT_EQ(store.read_chunks(other).size(), 2u);
  EXPECT_EQ(store.delete_samples(id, "op"), 0) << "again: nothing left";
  EXPECT_THROW(store.delete_samples(987654, "op"), db::NotFound);
  EXPECT_THROW(store.delete_samples(id, ""), db::InvalidArgument);
}
