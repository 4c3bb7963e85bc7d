#include "db/schema.hpp"

#include "db/errors.hpp"
#include "db/sqlite.hpp"
#include "db/store.hpp"
#include "temp_db.hpp"

#include <gtest/gtest.h>

namespace {

std::string text_of(db::sql::Connection& c, const std::string& sql) {
  auto st = c.prepare(sql);
  EXPECT_TRUE(st->step()) << sql;
  return st->column_text(0);
}

TEST(Schema, FreshStoreIsAtLatestVersionInWalMode) {
  db_test::TempDb tmp;
  {
    db::Store store(tmp.path());
    EXPECT_EQ(store.schema_version(), db::Store::latest_schema_version());
    EXPECT_GE(db::Store::latest_schema_version(), 2);
  }
  db::sql::Connection raw(tmp.path().string(), false, 1000);
  EXPECT_EQ(text_of(raw, "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(db::schema::current_version(raw), db::schema::latest_version());
}

TEST(Schema, MigratesVersionOneDatabaseKeepingItsData) {
  db_test::TempDb tmp;
  {
    // Build a database exactly as the first release left it, with data in it.
    db::sql::Connection raw(tmp.path().string(), false, 1000);
    ASSERT_EQ(db::schema::migrate(raw, 1), 1);
    raw.exec(
        "INSERT INTO models(name, version, parameters_json, provenance_json, created_ns) "
        "VALUES ('rig', 1, '{\"m_kg\":2.5}', '{}', 10);"
        "INSERT INTO runs(kind, status, started_ns, config_json, software_version) "
        "VALUES ('liftup', 'completed', 100, '{}', '0.0.1');"
        "INSERT INTO runs(kind, status, started_ns, config_json, software_version) "
        "VALUES ('recording', 'running', 200, '{}', '0.0.1');"
        "INSERT INTO sample_chunks(run_id, first_sample, sample_count, t0_ns, t_end_ns, minmax, "
        "data) VALUES (1, 0, 2, 100, 150, x'0000803f0000803f', x'0000803f0000803f');");
    // v1 has no FRF table and no counters yet.
    EXPECT_THROW(raw.exec("SELECT * FROM frf_points"), db::StorageError);
  }
  db::Store store(tmp.path());
  EXPECT_EQ(store.schema_version(), db::Store::latest_schema_version());
  const auto m = store.get_model(1);
  EXPECT_EQ(m.name, "rig");
  EXPECT_DOUBLE_EQ(m.parameters["m_kg"].get<double>(), 2.5);
  EXPECT_EQ(store.get_run(1).status, "completed");
  // v4 backfilled the per-run totals from the chunks already stored.
  EXPECT_EQ(store.get_run(1).chunk_count, 1);
  EXPECT_EQ(store.get_run(1).sample_count, 2);
  EXPECT_FALSE(store.get_run(1).parent_run_id.has_value());
  // The v1 run left running is recovered as aborted after migration.
  EXPECT_EQ(store.get_run(2).status, "aborted");
  EXPECT_EQ(store.recovered_run_ids(), std::vector<std::int64_t>{2});
  EXPECT_EQ(store.touchdown_count(), 0);
  EXPECT_TRUE(store.list_frf_points(1).empty());
  // The v3 immutability trigger is in place: a model used by a run cannot change.
  db::RunStart start;
  start.kind = "liftup";
  start.model_id = 1;
  store.begin_run(start);
  EXPECT_THROW(store.update_model(1, {{"m_kg", 3.0}}, {}), db::Conflict);
  EXPECT_EQ(store.integrity_check(), "ok");
}

TEST(Schema, RefusesDatabaseNewerThanTheProgram) {
  db_test::TempDb tmp;
  {
    db::sql::Connection raw(tmp.path().string(), false, 1000);
    raw.exec("PRAGMA user_version = 99");
  }
  try {
    db::Store store(tmp.path());
    FAIL() << "opened a database from the future";
  } catch (const db::StorageError& e) {
    EXPECT_NE(std::string(e.what()).find("99"), std::string::npos) << e.what();
  }
}

TEST(Schema, MigrationIsAllOrNothing) {
  db_test::TempDb tmp;
  db::sql::Connection raw(tmp.path().string(), false, 1000);
  ASSERT_EQ(db::schema::migrate(raw, 1), 1);
  // Sabotage v2: a table it creates already exists, so v2 must fail and leave v1 intact.
  raw.exec("CREATE TABLE frf_points(x)");
  EXPECT_THROW(db::schema::migrate(raw, 2), db::StorageError);
  EXPECT_EQ(db::schema::current_version(raw), 1);
  // v2's first statement (ALTER TABLE runs ADD parent_run_id) was rolled back too.
  EXPECT_THROW(raw.exec("SELECT parent_run_id FROM runs"), db::StorageError);
}

}  // namespace
