#pragma once
/// @file
/// db::Store — the commissioning server's SQLite store.
///
/// Threading: every write goes through one bounded queue to one writer thread, which batches
/// queued writes into a transaction (commit at ~10 Hz, when a batch fills, or at once when a
/// caller is waiting). Synchronous write methods return after their transaction has committed;
/// `append_chunk`/`try_append_chunk` return once the chunk is validated and queued (use
/// `flush()` to wait for it to commit). Reads run on a small pool of separate read connections
/// (WAL lets them run concurrently with the writer). All methods are thread-safe.
///
/// Errors: db::InvalidArgument, db::NotFound, db::Conflict, db::StorageError (db/errors.hpp).
/// A method that throws has changed nothing.
///
/// Sample layout: a chunk is keyed (run_id, first_sample), with t0_ns, sample_count, a
/// per-channel min/max BLOB (float32 pairs) and its data, stored compactly and losslessly
/// (db/chunk_codec.hpp) or as planar little-endian float32; every read returns the float32 values
/// appended, bit for bit. Sample k of a chunk was taken at t0_ns + k * 1e9 / sample_rate_hz.
///
/// Retention: with a budget (StoreOptions::budget_bytes), a chunk that would pass it first evicts
/// the samples of the oldest ended, unpinned runs (each keeps a permanent min/max summary and gets
/// a `storage` event); if it still does not fit, the run's recording ends (db::StorageFull).

#include "db/records.hpp"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace db {

struct StoreOptions {
  std::size_t queue_capacity_tasks{256};          ///< bounded write queue (tasks)
  std::size_t queue_capacity_bytes{256u << 20};   ///< bounded write queue (payload bytes)
  int batch_interval_ms{100};                     ///< commit cadence when nobody waits
  std::size_t max_batch_tasks{64};                ///< commit when a batch holds this many
  int read_connections{4};                        ///< size of the read pool
  int busy_timeout_ms{5000};
  std::int64_t read_mmap_bytes{1ll << 30};        ///< mmap window of read connections; 0: off
  /// Store new chunks compactly (db/chunk_codec.hpp); false: as plain float32, the layout of
  /// schema versions <= 4 (for comparisons; both read back identically).
  bool compact_chunks{true};
  /// Storage allowed for evictable samples (full-rate chunks and decimated recordings), bytes of
  /// disk pages; nullopt: unlimited. See "Budget and retention" in docs/storage.md.
  std::optional<std::int64_t> budget_bytes;
  /// Free space kept on the database's file system: a chunk that would grow the file below it
  /// evicts first, like one over the budget. 0: no floor.
  std::int64_t free_floor_bytes{0};
  /// Free bytes of the file system; default: statvfs of the database's directory. Tests inject one.
  std::function<std::optional<std::int64_t>()> free_space_probe;
};

class Store {
 public:
  /// Opens (creating if needed) the database at `path`, applies pending migrations in order,
  /// each in its own transaction, and runs crash recovery: every run still `running` becomes
  /// `aborted` (ended_ns = its last stored sample, or its start) and gets a `recovery` event.
  /// Throws db::StorageError if the file cannot be opened or is newer than this code.
  explicit Store(const std::filesystem::path& path, StoreOptions options = {});
  /// Drains and commits the write queue, then stops the writer thread.
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  /// Schema version of the open database (== latest_schema_version() after open).
  int schema_version() const;
  static int latest_schema_version();
  /// Runs aborted by crash recovery when this Store was opened.
  const std::vector<std::int64_t>& recovered_run_ids() const { return recovered_run_ids_; }

  /// Blocks until every write queued before this call has committed (a barrier).
  void flush();
  WriterStats writer_stats() const;
  /// `PRAGMA integrity_check` on a read connection: "ok" when healthy.
  std::string integrity_check() const;

  // ---- models -------------------------------------------------------------------------------
  /// Stores a new version of model lineage `name` (version = previous max + 1).
  ModelRecord create_model(const std::string& name, const nlohmann::json& parameters,
                           const nlohmann::json& provenance,
                           std::optional<std::int64_t> parent_id = std::nullopt);
  /// Replaces parameters/provenance of a model no gain set or run refers to yet.
  /// Throws db::Conflict if it is in use (create a new version instead).
  ModelRecord update_model(std::int64_t id, const nlohmann::json& parameters,
                           const nlohmann::json& provenance);
  /// Deletes an unused model. Throws db::Conflict if it is in use.
  void delete_model(std::int64_t id);
  ModelRecord get_model(std::int64_t id) const;
  /// Newest version of lineage `name` (or of any lineage if empty); nullopt if none stored.
  std::optional<ModelRecord> latest_model(const std::string& name = {}) const;
  std::vector<ModelRecord> list_models(const std::string& name = {}) const;

  // ---- gain sets ----------------------------------------------------------------------------
  GainSetRecord create_gain_set(const GainSetInput& input);
  /// Throws db::Conflict once a run refers to the gain set.
  void delete_gain_set(std::int64_t id);
  GainSetRecord get_gain_set(std::int64_t id) const;
  /// Newest first, a page at a time; optionally only those designed on `query.model_id`.
  GainSetPage list_gain_sets(const GainSetQuery& query = {}) const;
  /// Appends to the activation history; the latest activation is the active gain set.
  GainSetActivation activate_gain_set(std::int64_t id, const std::string& actor);
  /// Appends "none active" to the history with the reason: no gain set is active until the next
  /// activation (the server does this when the stored one no longer holds the current model).
  GainSetActivation clear_active_gain_set(const std::string& actor, const std::string& reason);
  std::optional<GainSetRecord> active_gain_set() const;
  std::vector<GainSetActivation> activation_history(int limit = 100) const;

  // ---- runs ---------------------------------------------------------------------------------
  /// Creates a run with status `running` and declares its channels and sample rate.
  RunRecord begin_run(const RunStart& start);
  /// Sets the final status (completed|failed|aborted), end time (default now), metrics and a
  /// detail text. Throws db::Conflict if the run is not running. Waits for queued chunks.
  RunRecord finish_run(std::int64_t run_id, const std::string& status,
                       const nlohmann::json& metrics = nlohmann::json::object(),
                       const std::string& detail = {},
                       std::optional<std::int64_t> ended_ns = std::nullopt);
  /// Merges `metrics` into the run's metrics object (any status).
  void update_run_metrics(std::int64_t run_id, const nlohmann::json& metrics);
  RunRecord get_run(std::int64_t run_id) const;
  RunPage list_runs(const RunQuery& query) const;

  // ---- samples ------------------------------------------------------------------------------
  /// Validates a chunk against the run's channels (size, finiteness, no overlap with earlier
  /// chunks) and queues it; blocks while the queue is full. Throws db::Conflict if the run is
  /// not running in this process, db::InvalidArgument for bad data.
  void append_chunk(std::int64_t run_id, ChunkInput chunk);
  /// Deletes the stored samples of an ended run to free space; the run itself, its metrics, FRF
  /// points and events stay, and its metrics record the deletion under "samples_deleted"
  /// ({samples, chunks, time, by}). Returns the samples removed (per channel). Throws db::NotFound,
  /// db::Conflict while the run is running. The file keeps its size: new recordings reuse the pages.
  std::int64_t delete_samples(std::int64_t run_id, const std::string& actor);
  /// Pins a run: its samples are never evicted. Pinning a pinned run changes nothing. Throws
  /// db::NotFound, db::Conflict if the run keeps no evictable samples (none recorded, or already
  /// evicted: the summary is kept anyway). Logs a `storage` event; returns the run.
  RunRecord pin_run(std::int64_t run_id, const std::string& actor);
  /// Unpins a run (its samples become evictable again once it has ended). Idempotent.
  RunRecord unpin_run(std::int64_t run_id, const std::string& actor);
  /// Budget, use, pins and evictions.
  StorageStatus storage_status() const;
  /// Replaces the budget and floor of StoreOptions (e.g. once the server knows what is stored);
  /// applies from the next chunk. Throws db::InvalidArgument for a negative value.
  void set_storage_limits(std::optional<std::int64_t> budget_bytes, std::int64_t free_floor_bytes);
  /// Calls `observer` for every `storage` event (an eviction, a pin or unpin, a recording stopped)
  /// stored after this call, in the order stored, on the writer thread once its transaction has
  /// committed (an event in a rolled-back transaction is never announced). It must be quick and
  /// must not block on the store; what it throws is dropped. Replaces the previous observer; an
  /// empty function stops the calls.
  void set_storage_event_observer(std::function<void(const EventRecord&)> observer);
  /// Why the run's recording ended for lack of room, if it did (the db::StorageFull message).
  std::optional<std::string> recording_stopped(std::int64_t run_id) const;
  /// Like append_chunk but returns false instead of blocking when the queue is full (nothing
  /// queued then). Both throw db::StorageFull once the run's recording has ended for lack of room
  /// (recording_stopped()); a chunk of a run recorded with record_mode "none" is validated and
  /// not stored.
  bool try_append_chunk(std::int64_t run_id, ChunkInput chunk);
  /// Range query with min/max decimation (see SampleSeries); runs without full-rate samples answer
  /// from their stored buckets (SampleSeries::source).
  SampleSeries read_samples(std::int64_t run_id, const SampleQuery& query) const;
  /// Stored chunks overlapping sample indexes [first_sample, first_sample + count), in order,
  /// with their data (bit-exact as appended). Empty for a run without full-rate samples.
  std::vector<ChunkRecord> read_chunks(std::int64_t run_id, std::int64_t first_sample = 0,
                                       std::int64_t count = INT64_MAX) const;
  /// Streams the run's samples as CSV to `out`, one chunk at a time (db::CsvExport): header
  /// `sample,t_ns,<name> [<unit>],...`, then one row per sample; floats in shortest
  /// round-trip form. `channels` empty: all. Returns the number of rows written.
  std::int64_t export_csv(std::int64_t run_id, std::ostream& out,
                          const std::vector<std::string>& channels = {}) const;

  /// Stores a trip/touchdown capture as a completed run (chunks of <= 100 ms), logs the event
  /// and, for a touchdown, increments the machine's touchdown counter — all in one transaction.
  CaptureResult store_capture(const CaptureInput& capture);

  // ---- FRF (identification) -----------------------------------------------------------------
  /// Appends frequency points to a run (frequency > 0, unique per run).
  void add_frf_points(std::int64_t run_id, const std::vector<FrfPoint>& points);
  /// Points ordered by frequency.
  std::vector<FrfPoint> list_frf_points(std::int64_t run_id) const;

  // ---- events and counters ------------------------------------------------------------------
  std::int64_t log_event(const EventInput& event);
  EventPage list_events(const EventQuery& query) const;
  /// Persisted machine counter of touchdowns (landings on the backup bearings).
  std::int64_t touchdown_count() const;
  std::int64_t increment_touchdown_count();

  // ---- tokens -------------------------------------------------------------------------------
  /// `hash_hex`: SHA-256 of the token as 64 hex digits (stored lower-case). Names are unique.
  TokenRecord add_token(const std::string& name, const std::string& role,
                        const std::string& hash_hex);
  std::optional<TokenRecord> find_token_by_hash(const std::string& hash_hex) const;
  std::vector<TokenRecord> list_tokens() const;
  void delete_token(const std::string& name);

  /// The store's internal state (db/store_impl.hpp); named here only so its translation units can
  /// pass it around.
  struct Impl;

 private:
  friend class CsvExport;  // reads chunks through the read pool, one per call
  std::unique_ptr<Impl> impl_;
  std::vector<std::int64_t> recovered_run_ids_;

  bool enqueue_chunk(std::int64_t run_id, ChunkInput chunk, bool block);
};

}  // namespace db
