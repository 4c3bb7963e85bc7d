#pragma once
/// @file
/// Plain records stored and returned by db::Store. Times are integer nanoseconds since the Unix
/// epoch (UTC) unless a field says otherwise; JSON documents are nlohmann::json objects/arrays.

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace db {

/// Kinds of run. Stored as the lower-case text in the `runs.kind` column.
/// liftup_sim: step IV simulated lift-up; liftup/land/rotation: step V on the rig;
/// identification: excitation + FRF; touchdown/trip: captures from the loop's pre-trigger ring;
/// recording: a plain operator-started recording.
inline constexpr const char* kRunKinds[] = {"liftup_sim", "liftup",   "land",
                                            "identification", "rotation", "touchdown",
                                            "trip",       "recording", "retune"};
/// Run status. `running` is the only non-final one; crash recovery turns it into `aborted`.
inline constexpr const char* kRunStatuses[] = {"running", "completed", "failed", "aborted"};
/// Event kinds of the event log.
/// `storage`: the store's own retention events (samples evicted to stay within the budget, a
/// recording ended because it could not fit, a run pinned or unpinned).
inline constexpr const char* kEventKinds[] = {"state_change", "trip",  "touchdown", "command",
                                              "auth",         "model", "gain_set",  "run",
                                              "recovery",     "job",   "error",     "storage"};
/// What a run keeps of its samples while it records (RunStart::record_mode):
/// full: every sample (compact, lossless); decimated: per-channel min/max of every
/// kDecimatedBucketSamples samples; none: no samples (the run's metrics, FRF and events only).
inline constexpr const char* kRecordModes[] = {"full", "decimated", "none"};
/// Samples per min/max bucket of a decimated recording (1 ms at 20 kHz).
inline constexpr std::int64_t kDecimatedBucketSamples = 20;
/// What a run holds now (RunRecord::samples):
/// full: full-rate chunks (possibly none yet); decimated: the min/max buckets of a decimated
/// recording; summary: only the permanent min/max summary (the finer data was evicted to stay
/// within the storage budget, or deleted by an operator); none: nothing (recorded with none).
inline constexpr const char* kSampleStates[] = {"full", "decimated", "summary", "none"};
/// Token roles.
inline constexpr const char* kTokenRoles[] = {"viewer", "operator"};

/// A stored model version. `name` is the lineage ("rig", "twin", ...); `version` counts from 1
/// within a name. Immutable once a gain set or run refers to it (`in_use`).
struct ModelRecord {
  std::int64_t id{};
  std::string name;
  std::int64_t version{};
  std::optional<std::int64_t> parent_id;  ///< the version this one was derived from
  nlohmann::json parameters;              ///< machine parameters (SI units)
  nlohmann::json provenance;              ///< where each parameter came from (datasheet, fit, ...)
  std::int64_t created_ns{};
  bool in_use{};                          ///< referenced by a gain set or a run
};

/// Input for a new gain set (a design result of steps II-III or a retune).
struct GainSetInput {
  std::int64_t model_id{};
  std::string name{"default"};     ///< lineage name; version counts from 1 within a name
  std::string method;              ///< "lqr", "pole_placement", ... ([a-z][a-z0-9_]*)
  nlohmann::json inputs;           ///< what was asked for: weights Q/R or desired poles
  nlohmann::json matrices;         ///< {"K":..,"K_I":..,"L":..} as nested arrays
  nlohmann::json closed_loop_poles;  ///< array of {"re":..,"im":..} (rad/s or z-plane; see doc)
  nlohmann::json observer_poles;     ///< array of {"re":..,"im":..}
  bool stable{};                   ///< stability verdict on model `model_id`
  nlohmann::json verdict;          ///< details of the verdict (margins, spectral radius, ...)
};

struct GainSetRecord {
  std::int64_t id{};
  std::int64_t model_id{};
  std::string name;
  std::int64_t version{};
  std::string method;
  nlohmann::json inputs;
  nlohmann::json matrices;
  nlohmann::json closed_loop_poles;
  nlohmann::json observer_poles;
  bool stable{};
  nlohmann::json verdict;
  std::int64_t created_ns{};
  bool in_use{};   ///< referenced by a run: immutable
  bool active{};   ///< the gain set of the most recent activation
};

/// Filter and page request for listing gain sets (newest first, keyset pagination on id).
struct GainSetQuery {
  std::optional<std::int64_t> model_id;    ///< only those designed on this model
  int page_size{50};                       ///< 1..kMaxPageSize
  std::string page_token;                  ///< empty: first page; else a next_page_token
};

struct GainSetPage {
  std::vector<GainSetRecord> gain_sets;    ///< newest first
  std::string next_page_token;             ///< empty when this is the last page
};

/// One entry of the "active gain set" history.
/// One row of the activation history. gain_set_id 0: the active gain set was cleared (`reason`
/// says why); none is active until the next activation.
struct GainSetActivation {
  std::int64_t id{};
  std::int64_t gain_set_id{};
  std::int64_t activated_ns{};
  std::string actor;
  std::string reason;
};

/// A sample channel of a run. Names: [A-Za-z][A-Za-z0-9_.]{0,63}; unit: up to 16 printable
/// ASCII characters (SI: "m", "A", "rad", "rad/s", "N", "1"); may be empty.
struct ChannelSpec {
  std::string name;
  std::string unit;
};

/// Input to begin a run.
struct RunStart {
  std::string kind;                        ///< one of kRunKinds
  std::optional<std::int64_t> gain_set_id; ///< the gain set the run used (makes it immutable)
  std::optional<std::int64_t> model_id;    ///< the model the run used (makes it immutable)
  nlohmann::json config = nlohmann::json::object();  ///< config snapshot
  std::string software_version;
  std::optional<std::int64_t> started_ns;  ///< defaults to now
  std::vector<ChannelSpec> channels;       ///< may be empty (run without samples)
  double sample_rate_hz{0.0};              ///< > 0 when channels are given
  std::optional<std::int64_t> parent_run_id;  ///< e.g. the lift-up a trip capture belongs to
  std::string record_mode{"full"};         ///< one of kRecordModes
};

struct RunRecord {
  std::int64_t id{};
  std::string kind;
  std::string status;
  std::int64_t started_ns{};
  std::optional<std::int64_t> ended_ns;
  std::optional<std::int64_t> gain_set_id;
  std::optional<std::int64_t> model_id;
  std::optional<std::int64_t> parent_run_id;
  nlohmann::json config;
  std::string software_version;
  nlohmann::json metrics;
  std::string status_detail;               ///< why it failed / was aborted
  std::vector<ChannelSpec> channels;
  double sample_rate_hz{0.0};
  std::int64_t sample_count{0};            ///< full-rate samples per channel stored (sum over chunks)
  std::int64_t chunk_count{0};
  std::string record_mode{"full"};         ///< one of kRecordModes
  std::string samples{"full"};             ///< one of kSampleStates
  bool pinned{false};                      ///< never evicted while pinned
  std::int64_t sample_bytes{0};            ///< storage its evictable samples take (counts toward the budget)
  /// Retention facts, each present only once it happened: "evicted" / "deleted"
  /// {time_ns, bytes, samples, chunks[, by]}, "recording_stopped" {time_ns, at_sample, reason}.
  nlohmann::json storage = nlohmann::json::object();
};

/// Filter and page request for listing runs (newest first, keyset pagination on id).
struct RunQuery {
  std::optional<std::string> kind;
  std::optional<std::string> status;
  int page_size{50};                       ///< 1..kMaxPageSize
  std::string page_token;                  ///< empty: first page; else a next_page_token
};

inline constexpr int kMaxPageSize = 1000;

struct RunPage {
  std::vector<RunRecord> runs;             ///< full records, newest first
  std::string next_page_token;             ///< empty when this is the last page
};

/// A range query over a run's samples.
struct SampleQuery {
  std::vector<std::string> channels;       ///< empty: all channels of the run
  std::optional<std::int64_t> from_ns;     ///< inclusive; default: run start
  std::optional<std::int64_t> to_ns;       ///< inclusive; default: last sample
  int max_points{2000};                    ///< points per channel, 2..kMaxPoints
};

inline constexpr int kMaxPoints = 1'000'000;

/// Result of a range query. If the range holds at most `max_points` samples the samples come
/// back raw (`decimated == false`, `t_ns[k]`, `values[c][k]`). Otherwise the range is cut into
/// max_points/2 equal time buckets and each non-empty bucket reports its start time and, per
/// channel, the min and the max of the samples in it (`min[c][b]`, `max[c][b]`): two points
/// per bucket, so a one-sample spike survives any decimation.
struct SampleSeries {
  std::vector<ChannelSpec> channels;
  /// Where the answer comes from: "samples" (full rate), "decimated" (a decimated recording's
  /// buckets) or "summary" (the permanent summary of a run whose finer data is gone). From
  /// buckets the answer is always decimated; a stored bucket wider than a query bucket adds its
  /// min/max to every query bucket it overlaps and its count to the one holding its start.
  std::string source{"samples"};
  std::int64_t resolution_ns{0};           ///< widest stored bucket in the range; 0 for "samples"
  double sample_rate_hz{0.0};
  bool decimated{false};
  std::int64_t from_ns{0};                 ///< the effective range
  std::int64_t to_ns{0};
  std::int64_t bucket_ns{0};               ///< decimated: bucket width
  std::int64_t samples_in_range{0};        ///< samples per channel that fell into the range
  std::vector<std::int64_t> t_ns;          ///< raw: sample times; decimated: bucket start times
  std::vector<std::int64_t> bucket_count;  ///< decimated: samples per bucket
  std::vector<std::vector<float>> values;  ///< raw only: [channel][sample]
  std::vector<std::vector<float>> min;     ///< decimated only: [channel][bucket]
  std::vector<std::vector<float>> max;     ///< decimated only: [channel][bucket]
};

/// A block of samples to append to a running run. Layout is planar: `data` holds
/// channel 0's `count` samples, then channel 1's, ... (size == count * channels).
/// Sample k of the chunk was taken at t0_ns + k * 1e9 / sample_rate_hz.
struct ChunkInput {
  std::int64_t first_sample{};   ///< index of the chunk's first sample within the run (>= 0)
  std::int64_t t0_ns{};          ///< time of the first sample
  std::int64_t count{};          ///< samples per channel, 1..kMaxChunkSamples
  std::vector<float> data;       ///< planar float32, count * channel_count values, finite
};

inline constexpr std::int64_t kMaxChunkSamples = 200'000;

/// One stored chunk's metadata (and, when asked for, its data).
struct ChunkRecord {
  std::int64_t first_sample{};
  std::int64_t t0_ns{};
  std::int64_t count{};
  std::vector<float> min;        ///< per channel
  std::vector<float> max;        ///< per channel
  std::vector<float> data;       ///< planar; filled by read_chunks only
};

/// A pre-trigger capture (trip or touchdown) stored as its own completed run in one transaction.
struct CaptureInput {
  std::string kind;              ///< "trip" or "touchdown"
  std::int64_t trigger_ns{};     ///< time of the event
  std::string cause;             ///< e.g. "clearance x_D > 0.25 mm"
  std::string actor;             ///< who/what triggered it ("loop", a token name)
  std::optional<std::int64_t> parent_run_id;
  std::optional<std::int64_t> gain_set_id;
  std::optional<std::int64_t> model_id;
  nlohmann::json config = nlohmann::json::object();
  std::string software_version;
  std::vector<ChannelSpec> channels;
  double sample_rate_hz{0.0};
  std::int64_t t0_ns{};          ///< time of the ring's first sample
  std::int64_t count{};          ///< samples per channel in the ring
  std::vector<float> data;       ///< planar, count * channels
  nlohmann::json details = nlohmann::json::object();  ///< extra event details
};

struct CaptureResult {
  std::int64_t run_id{};
  std::int64_t event_id{};
  std::int64_t touchdown_count{};  ///< the machine's count after this capture
};

/// One frequency point of a measured frequency response (identification runs).
/// `response` is a complex matrix {"re":[[...]],"im":[[...]]} (outputs x inputs, SI units per A);
/// `coherence` a real matrix of the same shape in [0,1]; `snr_db` any JSON (matrix or number).
struct FrfPoint {
  double frequency_hz{};
  nlohmann::json response;
  nlohmann::json coherence;
  nlohmann::json snr_db;
};

struct EventInput {
  std::string kind;                        ///< one of kEventKinds
  std::string actor;                       ///< token name, role, "loop", "server"
  std::optional<std::int64_t> run_id;
  nlohmann::json details = nlohmann::json::object();
  std::optional<std::int64_t> t_ns;        ///< defaults to now
};

struct EventRecord {
  std::int64_t id{};
  std::int64_t t_ns{};
  std::string kind;
  std::string actor;
  std::optional<std::int64_t> run_id;
  nlohmann::json details;
};

struct EventQuery {
  std::optional<std::string> kind;
  std::optional<std::int64_t> run_id;
  int page_size{100};
  std::string page_token;
};

struct EventPage {
  std::vector<EventRecord> events;         ///< newest first
  std::string next_page_token;
};

/// An access token. Only the SHA-256 of the token is stored, as 64 lower-case hex digits.
struct TokenRecord {
  std::int64_t id{};
  std::string name;
  std::string role;                        ///< "viewer" | "operator"
  std::string hash_hex;
  std::int64_t created_ns{};
};

/// Counters of the writer thread (for /api/rig/state and the benchmark).
struct WriterStats {
  std::uint64_t tasks_committed{0};
  std::uint64_t transactions{0};
  std::uint64_t chunks_committed{0};
  std::uint64_t async_failures{0};         ///< fire-and-forget writes that failed
  std::string last_async_error;
  std::int64_t last_async_error_ns{0};     ///< wall clock (ns since the epoch) of the last one; 0: none
  std::size_t queue_depth{0};
};

/// The storage budget and what uses it (Store::storage_status()). Bytes are on-disk pages as
/// SQLite lays them out (see docs/storage.md, "Budget and retention").
struct StorageStatus {
  std::optional<std::int64_t> budget_bytes;  ///< evictable sample storage allowed; nullopt: unlimited
  std::int64_t free_floor_bytes{0};          ///< free space kept on the file system
  std::int64_t used_bytes{0};                ///< evictable samples stored now (full-rate and decimated)
  std::int64_t pinned_bytes{0};              ///< the part of used_bytes in pinned runs
  std::int64_t pinned_runs{0};
  std::int64_t summary_bytes{0};             ///< permanent summaries (never evicted, not in the budget)
  std::int64_t evicted_runs{0};              ///< runs whose samples went to stay within the budget
  std::int64_t evicted_bytes{0};             ///< bytes those evictions freed, all time
  std::int64_t file_bytes{0};                ///< database file (pages in use and free)
  std::optional<std::int64_t> disk_free_bytes;  ///< free space of the file system now
  /// The last recording that could not fit even after eviction: {run_id, time_ns, at_sample, reason}.
  nlohmann::json last_recording_stopped;     ///< null when none since the store was opened
};

}  // namespace db
