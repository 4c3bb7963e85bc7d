// A database written by the last schema-version-4 release (tests/support/data/schema_v4/schema_v4.sqlite, made by
// make_schema_v4_fixture.sh there) opens, migrates in place in one transaction, and keeps
// everything: its plain float32 chunks read back bit for bit, its storage is accounted, and the
// budget evicts them like new ones.
#include "db/csv_export.hpp"
#include "db/errors.hpp"
#include "db/schema.hpp"
#include "db/sqlite.hpp"
#include "db/storage_budget.hpp"
#include "db/store.hpp"
#include "tests/support/data/schema_v4/schema_v4_content.hpp"
#include "temp_db.hpp"

#include <gtest/gtest.h>

#include <filesystem>

namespace {

namespace f = db_fixture;

std::filesystem::path fixture_copy(const db_test::TempDb& tmp) {
  const std::filesystem::path src = std::filesystem::path(BC_DB_FIXTURE_DIR) / "schema_v4.sqlite";
  std::filesystem::copy_file(src, tmp.path(), std::filesystem::copy_options::overwrite_existing);
  return tmp.path();
}

std::vector<db::RunRecord> all_runs(db::Store& store) {
  db::RunQuery q;
  q.page_size = 100;
  auto runs = store.list_runs(q).runs;
  std::reverse(runs.begin(), runs.end());  // oldest first
  return runs;
}

TEST(Migration, VersionFourFixtureIsWhatTheOldStoreWrote) {
  db_test::TempDb tmp;
  db::sql::Connection raw(fixture_copy(tmp).string(), true, 1000);
  EXPECT_EQ(db::schema::current_version(raw), 4) << "rebuild the fixture with make_schema_v4_fixture.sh";
  auto st = raw.prepare("SELECT COUNT(*), SUM(length(data) = sample_count * 4 * 4) FROM sample_chunks");
  ASSERT_TRUE(st->step());
  EXPECT_EQ(st->column_int(0), 7) << "3 + 3 chunks of two runs and a capture's one";
  EXPECT_EQ(st->column_int(1), 7) << "all plain float32";
}

TEST(Migration, VersionFourDatabaseMigratesInPlaceAndKeepsEverything) {
  db_test::TempDb tmp;
  const auto path = fixture_copy(tmp);
  std::int64_t expected_bytes = 0;
  {
    db::sql::Connection raw(path.string(), true, 1000);
    auto st = raw.prepare("SELECT length(data), length(minmax) FROM sample_chunks");
    while (st->step()) expected_bytes += db::chunk_storage_bytes(st->column_int(0), st->column_int(1), 4096);
  }
  db::Store store(path);
  EXPECT_EQ(store.schema_version(), db::Store::latest_schema_version());
  EXPECT_TRUE(store.recovered_run_ids().empty());
  const auto runs = all_runs(store);
  ASSERT_EQ(runs.size(), 4u);
  EXPECT_EQ(runs[0].kind, "liftup");
  EXPECT_EQ(runs[1].kind, "identification");
  EXPECT_EQ(runs[2].kind, "recording");
  EXPECT_EQ(runs[3].kind, "touchdown");
  for (const int i : {0, 1}) {
    const auto& r = runs[static_cast<std::size_t>(i)];
    EXPECT_EQ(r.metrics["fixture_run"].get<int>(), i + 1);
    EXPECT_EQ(r.record_mode, "full");
    EXPECT_EQ(r.samples, "full");
    EXPECT_FALSE(r.pinned);
    EXPECT_EQ(r.sample_count, f::kSamples);
    const auto chunks = store.read_chunks(r.id);
    ASSERT_EQ(chunks.size(), 3u);
    for (const auto& ch : chunks)
      for (std::size_t c = 0; c < f::kChannels; ++c)
        for (std::int64_t k = 0; k < ch.count; ++k)
          ASSERT_EQ(ch.data[c * static_cast<std::size_t>(ch.count) + static_cast<std::size_t>(k)],
                    f::value(i + 1, c, ch.first_sample + k))
              << "run " << r.id << " channel " << c << " sample " << ch.first_sample + k;
  }
  // The run whose samples were deleted before summaries existed keeps nothing, and says so.
  EXPECT_EQ(runs[2].samples, "none");
  EXPECT_EQ(runs[2].storage["deleted"]["by"].get<std::string>(), "op");
  EXPECT_EQ(store.list_frf_points(runs[1].id).size(), 3u);
  EXPECT_EQ(store.touchdown_count(), 1);
  EXPECT_EQ(store.active_gain_set()->id, runs[0].gain_set_id);
  EXPECT_TRUE(store.find_token_by_hash(std::string(64, 'a')).has_value());
  EXPECT_EQ(store.latest_model("rig")->parameters["rotor_mass_kg"].get<double>(), 2.5);
  // The storage of the old chunks is accounted as the store accounts new ones.
  EXPECT_EQ(store.storage_status().used_bytes, expected_bytes);
  std::int64_t sum = 0;
  for (const auto& r : runs) sum += r.sample_bytes;
  EXPECT_EQ(sum, expected_bytes);
  EXPECT_EQ(store.integrity_check(), "ok");
}

TEST(Migration, OldChunksAreEvictedIntoSummariesByTheBudget) {
  db_test::TempDb tmp;
  const auto path = fixture_copy(tmp);
  std::int64_t used = 0;
  {
    db::Store store(path);
    used = store.storage_status().used_bytes;
  }
  db::StoreOptions o;
  o.budget_bytes = used;  // full: the next chunk evicts the oldest run
  db::Store store(path, o);
  db::RunStart s;
  s.kind = "liftup";
  s.channels = f::channels();
  s.sample_rate_hz = f::kRateHz;
  s.started_ns = f::run_start(9);
  const auto run = store.begin_run(s);
  store.append_chunk(run.id, f::chunk(9, 0, f::kChunkSamples, f::run_start(9)));
  store.finish_run(run.id, "completed", nlohmann::json::object(), "", f::run_start(9) + (f::kChunkSamples - 1) * f::kPeriodNs);
  const auto runs = all_runs(store);
  EXPECT_EQ(runs[0].samples, "summary") << "the oldest ended run went first";
  EXPECT_EQ(runs[1].samples, "full");
  db::SampleQuery q;
  q.max_points = 100'000;
  q.channels = {"cycle"};
  const auto series = store.read_samples(runs[0].id, q);
  EXPECT_EQ(series.source, "summary");
  EXPECT_EQ(series.samples_in_range, f::kSamples);
  // The counter's buckets: min is the first sample of the bucket, max the last.
  std::int64_t first = 0;
  for (std::size_t b = 0; b < series.t_ns.size(); ++b) {
    EXPECT_EQ(series.min[0][b], f::value(1, 3, first));
    first += series.bucket_count[b];
    EXPECT_EQ(series.max[0][b], f::value(1, 3, first - 1));
  }
  EXPECT_LE(store.storage_status().used_bytes, used);
  EXPECT_EQ(store.integrity_check(), "ok");
}

TEST(Migration, AFailedMigrationLeavesVersionFourIntact) {
  db_test::TempDb tmp;
  const auto path = fixture_copy(tmp);
  {
    db::sql::Connection raw(path.string(), false, 1000);
    raw.exec("CREATE TABLE sample_summaries(x)");  // v5 creates it: v5 must fail
  }
  EXPECT_THROW(db::Store store(path), db::StorageError);
  db::sql::Connection raw(path.string(), true, 1000);
  EXPECT_EQ(db::schema::current_version(raw), 4);
  EXPECT_THROW(raw.exec("SELECT record_mode FROM runs"), db::StorageError) << "v5's first statement was rolled back";
  auto st = raw.prepare("SELECT COUNT(*) FROM sample_chunks");
  st->step();
  EXPECT_EQ(st->column_int(0), 7);
}

}  // namespace
