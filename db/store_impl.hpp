#pragma once
/// @file
/// Internals shared by the store's translation units (not part of the public API).

#include "db/errors.hpp"
#include "db/read_pool.hpp"
#include "db/records.hpp"
#include "db/sample_summary.hpp"
#include "db/sqlite.hpp"
#include "db/store.hpp"
#include "db/writer.hpp"

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace db {

/// Set by the writer when a run's recording ends for lack of room; read by callers appending.
struct RecordingStop {
  std::atomic<bool> stopped{false};
  mutable std::mutex mutex;
  std::string reason;  ///< the db::StorageFull message

  void set(const std::string& why) {
    std::lock_guard lock(mutex);
    reason = why;
    stopped.store(true);
  }
  std::string get() const {
    std::lock_guard lock(mutex);
    return reason;
  }
};

/// Recording state of a run this process has open: what the next chunk must satisfy.
struct OpenRun {
  std::size_t channel_count{0};
  double sample_rate_hz{0.0};
  std::string record_mode{"full"};
  std::int64_t next_first_sample{0};   ///< chunks must start at or after this index
  std::int64_t last_t_end_ns{INT64_MIN};
  std::shared_ptr<RecordingStop> stop = std::make_shared<RecordingStop>();
};

struct Store::Impl {
  std::string path;
  StoreOptions options;
  int schema_version{0};
  std::int64_t page_size{4096};
  std::unique_ptr<Writer> writer;
  std::unique_ptr<ReadPool> reads;
  std::mutex open_runs_mutex;
  std::map<std::int64_t, OpenRun> open_runs;
  mutable std::mutex status_mutex;
  nlohmann::json last_recording_stopped;  ///< StorageStatus::last_recording_stopped
  /// The limits in force (Store::set_storage_limits may change them while recording).
  std::atomic<std::int64_t> budget_bytes{-1};  ///< -1: unlimited
  std::atomic<std::int64_t> free_floor_bytes{0};

  std::optional<std::int64_t> budget() const {
    const std::int64_t b = budget_bytes.load();
    return b < 0 ? std::nullopt : std::optional<std::int64_t>(b);
  }
  std::optional<std::int64_t> free_space() const;
  /// Store::set_storage_event_observer's function and the last event id it was given (or had
  /// stored before it was set); both used on the writer thread only.
  std::function<void(const EventRecord&)> storage_event_observer;
  std::int64_t announced_event_id{0};
};

namespace detail {

/// After a commit: hands the `storage` events stored since the last call to the observer.
void announce_storage_events(sql::Connection& c, Store::Impl& impl);

/// Row loaders; each throws db::NotFound naming the id.
ModelRecord load_model(sql::Connection& c, std::int64_t id);
GainSetRecord load_gain_set(sql::Connection& c, std::int64_t id);
RunRecord load_run(sql::Connection& c, std::int64_t id);
std::vector<ChannelSpec> load_channels(sql::Connection& c, std::int64_t run_id);
/// Whether a row with this id exists in `table` (a fixed table name, never user input).
bool row_exists(sql::Connection& c, const char* table, std::int64_t id);
/// Throws db::InvalidArgument("<field> <id> does not exist") for a dangling reference.
void require_reference(sql::Connection& c, const char* table, const char* field,
                       std::optional<std::int64_t> id);
/// Outcome of storing evictable rows: whether they fit, and the storage they take (or would).
struct Placement {
  bool stored{false};
  std::int64_t bytes{0};
};
/// Encodes (compact when enabled and smaller) and inserts the chunk row (minmax computed by the
/// caller), making room first; adds its storage to the run's and the store's totals. Stores
/// nothing if it does not fit even after eviction.
Placement insert_chunk(sql::Connection& c, Store::Impl& impl, std::int64_t run_id,
                  const ChunkInput& chunk, double sample_rate_hz, const std::vector<float>& min_max);
/// Inserts min/max buckets of a run as summary rows (<= summary::kRowBuckets each). Evictable
/// rows (permanent = false: a decimated recording) count toward the budget: room is made first,
/// and nothing is stored if they do not fit. Permanent rows are always stored.
Placement insert_summary(sql::Connection& c, Store::Impl& impl, std::int64_t run_id,
                    const summary::Buckets& buckets, bool permanent);
/// Makes `bytes` of room for run `run_id` (never evicted here) within the budget and above the
/// floor by evicting the samples of the oldest ended, unpinned runs. Returns false if even
/// evicting all of them is not enough (then nothing is evicted).
bool make_room(sql::Connection& c, Store::Impl& impl, std::int64_t run_id, std::int64_t bytes);
/// Replaces a run's evictable samples (chunks or a decimated recording's buckets) by its
/// permanent summary, sets `samples` to "summary", records storage[reason] and logs a `storage`
/// event. `reason`: "evicted" (budget) or "deleted" (by `actor`). Returns the bytes freed.
std::int64_t remove_samples(sql::Connection& c, Store::Impl& impl, std::int64_t run_id,
                            const char* reason, const std::string& actor);
/// Records that a run's recording ended for lack of room (storage.recording_stopped, a storage
/// event) and returns the db::StorageFull message.
std::string stop_recording(sql::Connection& c, Store::Impl& impl, std::int64_t run_id,
                           std::int64_t at_sample, std::int64_t bytes_needed);
/// Adds `delta` bytes to the run's sample_bytes and to the store's total.
void add_sample_bytes(sql::Connection& c, std::int64_t run_id, std::int64_t delta);
/// The store's total of evictable sample storage (machine counter "sample_bytes").
std::int64_t used_sample_bytes(sql::Connection& c);
/// Why a run has no full-rate samples to export (for db::Conflict): recorded decimated or none,
/// or its samples were evicted or deleted (when, and that its summary plots).
std::string no_full_rate_samples(const RunRecord& run);
/// Decodes a stored chunk BLOB (compact or planar float32) into planar floats.
void decode_chunk(std::span<const std::byte> data, std::size_t channels, std::size_t count,
                  std::vector<float>& out);
/// Inserts an event row, returns its id.
std::int64_t insert_event(sql::Connection& c, const EventInput& event);
/// Increments a machine counter, returns the new value.
std::int64_t increment_counter(sql::Connection& c, const char* name);
/// Keyset page tokens: "<prefix><last id>".
std::string make_page_token(const char* prefix, std::int64_t last_id);
std::int64_t parse_page_token(const char* prefix, const std::string& token);

}  // namespace detail

/// Checks of a run's header fields shared by begin_run and store_capture.
void validate_run_header(const std::string& kind, const nlohmann::json& config,
                         const std::string& software_version,
                         const std::vector<ChannelSpec>& channels, double sample_rate_hz);
/// Inserts a run row and its channels (checks references); returns the id.
std::int64_t insert_run(sql::Connection& c, const std::string& kind, const std::string& status,
                        std::int64_t started_ns, std::optional<std::int64_t> ended_ns,
                        std::optional<std::int64_t> gain_set_id,
                        std::optional<std::int64_t> model_id,
                        std::optional<std::int64_t> parent_run_id, const std::string& config_text,
                        const std::string& software_version,
                        const std::vector<ChannelSpec>& channels, double sample_rate_hz,
                        const std::string& detail, const std::string& record_mode = "full");
/// Checks a planar block: size == count * channels, count in 1..kMaxChunkSamples, all finite.
void validate_block(const char* what, std::int64_t count, std::size_t channels,
                    const std::vector<float>& data);

}  // namespace db
