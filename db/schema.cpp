#include "db/schema.hpp"

#include "db/errors.hpp"
#include "db/storage_budget.hpp"

#include <array>
#include <string>

namespace db::schema {
namespace {

// v5's data step: the storage each run's chunks take, by the same arithmetic the store uses for
// new chunks (db/storage_budget.hpp). length() of a BLOB reads only the record header.
void backfill_sample_bytes(sql::Connection& c) {
  std::int64_t page_size = 4096;
  {
    auto st = c.prepare("PRAGMA page_size");
    if (st->step()) page_size = st->column_int(0);
  }
  std::int64_t total = 0;
  {
    auto upd = c.prepare("UPDATE runs SET sample_bytes = ?1 WHERE id = ?2");
    auto st = c.prepare(
        "SELECT run_id, length(data), length(minmax) FROM sample_chunks ORDER BY run_id");
    std::int64_t run = -1, bytes = 0;
    const auto store = [&] {
      if (run < 0) return;
      upd->bind(1, bytes);
      upd->bind(2, run);
      upd->exec();
      upd->reset();
      total += bytes;
    };
    while (st->step()) {
      if (st->column_int(0) != run) {
        store();
        run = st->column_int(0);
        bytes = 0;
      }
      bytes += chunk_storage_bytes(st->column_int(1), st->column_int(2), page_size);
    }
    store();
  }
  auto st = c.prepare("UPDATE machine_counters SET value = ? WHERE name = 'sample_bytes'");
  st->bind(1, total);
  st->exec();
}

struct Migration {
  const char* sql;
  void (*data_step)(sql::Connection&);  ///< runs after `sql`, in the same transaction; may be null
};

// Migrations are append-only: never edit one that has shipped; add the next instead.
constexpr std::array<Migration, 6> kMigrations = {{
    // v1: models, gain sets, runs with channels and sample chunks, events, tokens.
    {R"sql(
CREATE TABLE models(
  id              INTEGER PRIMARY KEY,
  name            TEXT    NOT NULL,
  version         INTEGER NOT NULL CHECK(version >= 1),
  parent_id       INTEGER REFERENCES models(id),
  parameters_json TEXT    NOT NULL,
  provenance_json TEXT    NOT NULL,
  created_ns      INTEGER NOT NULL,
  UNIQUE(name, version));

CREATE TABLE gain_sets(
  id                     INTEGER PRIMARY KEY,
  model_id               INTEGER NOT NULL REFERENCES models(id),
  name                   TEXT    NOT NULL,
  version                INTEGER NOT NULL CHECK(version >= 1),
  method                 TEXT    NOT NULL,
  inputs_json            TEXT    NOT NULL,
  matrices_json          TEXT    NOT NULL,
  closed_loop_poles_json TEXT    NOT NULL,
  observer_poles_json    TEXT    NOT NULL,
  stable                 INTEGER NOT NULL CHECK(stable IN (0, 1)),
  verdict_json           TEXT    NOT NULL,
  created_ns             INTEGER NOT NULL,
  UNIQUE(name, version));
CREATE INDEX gain_sets_model ON gain_sets(model_id);

CREATE TABLE runs(
  id               INTEGER PRIMARY KEY,
  kind             TEXT    NOT NULL,
  status           TEXT    NOT NULL CHECK(status IN ('running','completed','failed','aborted')),
  started_ns       INTEGER NOT NULL,
  ended_ns         INTEGER,
  gain_set_id      INTEGER REFERENCES gain_sets(id),
  model_id         INTEGER REFERENCES models(id),
  config_json      TEXT    NOT NULL,
  software_version TEXT    NOT NULL,
  metrics_json     TEXT    NOT NULL DEFAULT '{}',
  status_detail    TEXT    NOT NULL DEFAULT '',
  sample_rate_hz   REAL    NOT NULL DEFAULT 0);
CREATE INDEX runs_kind ON runs(kind, id);
CREATE INDEX runs_status ON runs(status, id);
CREATE INDEX runs_model ON runs(model_id);
CREATE INDEX runs_gain_set ON runs(gain_set_id);

CREATE TABLE run_channels(
  run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  idx    INTEGER NOT NULL,
  name   TEXT    NOT NULL,
  unit   TEXT    NOT NULL,
  PRIMARY KEY(run_id, idx),
  UNIQUE(run_id, name)) WITHOUT ROWID;

-- data is the last column so metadata reads never walk the BLOB's overflow pages.
CREATE TABLE sample_chunks(
  id           INTEGER PRIMARY KEY,
  run_id       INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  first_sample INTEGER NOT NULL CHECK(first_sample >= 0),
  sample_count INTEGER NOT NULL CHECK(sample_count > 0),
  t0_ns        INTEGER NOT NULL,
  t_end_ns     INTEGER NOT NULL,
  minmax       BLOB    NOT NULL,
  data         BLOB    NOT NULL,
  UNIQUE(run_id, first_sample));
CREATE INDEX sample_chunks_time ON sample_chunks(run_id, t_end_ns);

CREATE TABLE events(
  id           INTEGER PRIMARY KEY,
  t_ns         INTEGER NOT NULL,
  kind         TEXT    NOT NULL,
  actor        TEXT    NOT NULL,
  run_id       INTEGER REFERENCES runs(id) ON DELETE SET NULL,
  details_json TEXT    NOT NULL);
CREATE INDEX events_kind ON events(kind, id);
CREATE INDEX events_run ON events(run_id, id);

CREATE TABLE tokens(
  id         INTEGER PRIMARY KEY,
  name       TEXT    NOT NULL UNIQUE,
  role       TEXT    NOT NULL CHECK(role IN ('viewer','operator')),
  hash_hex   TEXT    NOT NULL UNIQUE CHECK(length(hash_hex) = 64),
  created_ns INTEGER NOT NULL);
)sql", nullptr},
    // v2: parent run of captures, active gain set history, FRF points, machine counters.
    {R"sql(
ALTER TABLE runs ADD COLUMN parent_run_id INTEGER REFERENCES runs(id);

CREATE TABLE gain_set_activations(
  id           INTEGER PRIMARY KEY,
  gain_set_id  INTEGER NOT NULL REFERENCES gain_sets(id),
  activated_ns INTEGER NOT NULL,
  actor        TEXT    NOT NULL);

CREATE TABLE frf_points(
  run_id         INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  frequency_hz   REAL    NOT NULL CHECK(frequency_hz > 0),
  response_json  TEXT    NOT NULL,
  coherence_json TEXT    NOT NULL,
  snr_db_json    TEXT    NOT NULL,
  PRIMARY KEY(run_id, frequency_hz)) WITHOUT ROWID;

CREATE TABLE machine_counters(
  name  TEXT PRIMARY KEY,
  value INTEGER NOT NULL) WITHOUT ROWID;
INSERT INTO machine_counters(name, value) VALUES ('touchdown_count', 0);
)sql", nullptr},
    // v3: immutability as a backstop in the schema itself (the store checks first, with a
    // message naming the id). Deleting a used row is already refused by the foreign keys.
    {R"sql(
CREATE TRIGGER models_immutable_when_used BEFORE UPDATE ON models
WHEN EXISTS (SELECT 1 FROM gain_sets WHERE model_id = OLD.id)
  OR EXISTS (SELECT 1 FROM runs WHERE model_id = OLD.id)
BEGIN SELECT RAISE(ABORT, 'model is referenced by a gain set or run and is immutable'); END;

CREATE TRIGGER gain_sets_immutable_when_used BEFORE UPDATE ON gain_sets
WHEN EXISTS (SELECT 1 FROM runs WHERE gain_set_id = OLD.id)
BEGIN SELECT RAISE(ABORT, 'gain set is referenced by a run and is immutable'); END;

CREATE TRIGGER sample_chunks_append_only BEFORE UPDATE ON sample_chunks
BEGIN SELECT RAISE(ABORT, 'sample chunks are append-only'); END;
)sql", nullptr},
    // v4: per-run chunk and sample totals kept up to date by a trigger, so listing runs and
    // opening a range query no longer sum over every chunk row (backfilled here).
    {R"sql(
ALTER TABLE runs ADD COLUMN chunk_count INTEGER NOT NULL DEFAULT 0;
ALTER TABLE runs ADD COLUMN sample_count INTEGER NOT NULL DEFAULT 0;
UPDATE runs SET
  chunk_count  = (SELECT COUNT(*) FROM sample_chunks c WHERE c.run_id = runs.id),
  sample_count = (SELECT COALESCE(SUM(c.sample_count), 0) FROM sample_chunks c
                  WHERE c.run_id = runs.id);
CREATE TRIGGER sample_chunks_totals AFTER INSERT ON sample_chunks
BEGIN
  UPDATE runs SET chunk_count = chunk_count + 1, sample_count = sample_count + NEW.sample_count
  WHERE id = NEW.run_id;
END;
)sql", nullptr},
    // v5: storage budget and retention. Per-run storage of evictable samples and its total
    // (kept by the store in the same transactions as the rows), pins, what each run keeps of its
    // samples, retention facts, min/max summaries (decimated recordings and the permanent
    // summaries of runs whose finer data is gone). Compact chunks need no column: a chunk BLOB of
    // exactly count x channels x 4 bytes is planar float32, any other size is compact.
    {R"sql(
ALTER TABLE runs ADD COLUMN record_mode TEXT NOT NULL DEFAULT 'full'
  CHECK(record_mode IN ('full','decimated','none'));
ALTER TABLE runs ADD COLUMN samples TEXT NOT NULL DEFAULT 'full'
  CHECK(samples IN ('full','decimated','summary','none'));
ALTER TABLE runs ADD COLUMN pinned INTEGER NOT NULL DEFAULT 0 CHECK(pinned IN (0, 1));
ALTER TABLE runs ADD COLUMN sample_bytes INTEGER NOT NULL DEFAULT 0;
ALTER TABLE runs ADD COLUMN storage_json TEXT NOT NULL DEFAULT '{}';
-- Runs whose samples an operator deleted before summaries existed keep nothing.
UPDATE runs SET samples = 'none',
  storage_json = json_object('deleted', json_extract(metrics_json, '$.samples_deleted'))
WHERE chunk_count = 0 AND json_extract(metrics_json, '$.samples_deleted') IS NOT NULL;
-- Eviction candidates, oldest ended first.
CREATE INDEX runs_evictable ON runs(ended_ns, id)
  WHERE sample_bytes > 0 AND pinned = 0 AND status <> 'running';

CREATE TABLE sample_summaries(
  id           INTEGER PRIMARY KEY,
  run_id       INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  permanent    INTEGER NOT NULL CHECK(permanent IN (0, 1)),
  first_sample INTEGER NOT NULL CHECK(first_sample >= 0),
  sample_count INTEGER NOT NULL CHECK(sample_count > 0),
  t0_ns        INTEGER NOT NULL,
  t_end_ns     INTEGER NOT NULL,
  bucket_count INTEGER NOT NULL CHECK(bucket_count > 0),
  widest_ns    INTEGER NOT NULL,
  buckets      BLOB    NOT NULL,
  UNIQUE(run_id, permanent, first_sample));
CREATE INDEX sample_summaries_time ON sample_summaries(run_id, permanent, t_end_ns);

INSERT INTO machine_counters(name, value) VALUES ('sample_bytes', 0);
)sql", backfill_sample_bytes},
    // v6: the active gain set can be cleared with a reason (a row with no gain set: none is active
    // from then on), e.g. when the stored one is unstable on the model the server starts with.
    {R"sql(
CREATE TABLE gain_set_activations_v6(
  id           INTEGER PRIMARY KEY,
  gain_set_id  INTEGER REFERENCES gain_sets(id),
  activated_ns INTEGER NOT NULL,
  actor        TEXT    NOT NULL,
  reason       TEXT    NOT NULL DEFAULT '');
INSERT INTO gain_set_activations_v6(id, gain_set_id, activated_ns, actor)
  SELECT id, gain_set_id, activated_ns, actor FROM gain_set_activations;
DROP TABLE gain_set_activations;
ALTER TABLE gain_set_activations_v6 RENAME TO gain_set_activations;
)sql", nullptr},
}};

}  // namespace

int latest_version() { return static_cast<int>(kMigrations.size()); }

int current_version(sql::Connection& c) {
  auto st = c.prepare("PRAGMA user_version");
  if (!st->step()) throw StorageError("PRAGMA user_version returned no row");
  return static_cast<int>(st->column_int(0));
}

int migrate(sql::Connection& c, int target) {
  int version = current_version(c);
  if (version > latest_version()) {
    throw StorageError("database schema version " + std::to_string(version) +
                       " is newer than this program's " + std::to_string(latest_version()));
  }
  if (target < version || target > latest_version()) {
    throw InvalidArgument("migration target " + std::to_string(target) + " outside " +
                          std::to_string(version) + ".." + std::to_string(latest_version()));
  }
  while (version < target) {
    const int next = version + 1;
    sql::Transaction tx(c, /*immediate=*/true);
    try {
      const Migration& m = kMigrations[static_cast<std::size_t>(version)];
      c.exec(m.sql);
      if (m.data_step != nullptr) m.data_step(c);
      c.exec("PRAGMA user_version = " + std::to_string(next));
    } catch (const std::exception& e) {
      throw StorageError("migration to schema version " + std::to_string(next) +
                         " failed: " + e.what());
    }
    tx.commit();
    version = next;
  }
  return version;
}

}  // namespace db::schema
