#pragma once
/// @file
/// Internals shared by the store's translation units (not part of the public API).

#include "db/errors.hpp"
#include "db/read_pool.hpp"
#include "db/records.hpp"
#include "db/sqlite.hpp"
#include "db/store.hpp"
#include "db/writer.hpp"

#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace db {

/// Recording state of a run this process has open: what the next chunk must satisfy.
struct OpenRun {
  std::size_t channel_count{0};
  double sample_rate_hz{0.0};
  std::int64_t next_first_sample{0};   ///< chunks must start at or after this index
  std::int64_t last_t_end_ns{INT64_MIN};
};

struct Store::Impl {
  std::string path;
  StoreOptions options;
  int schema_version{0};
  std::unique_ptr<Writer> writer;
  std::unique_ptr<ReadPool> reads;
  std::mutex open_runs_mutex;
  std::map<std::int64_t, OpenRun> open_runs;
};

namespace detail {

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
/// Inserts the chunk row (minmax computed by the caller).
void insert_chunk(sql::Connection& c, std::int64_t run_id, const ChunkInput& chunk,
                  double sample_rate_hz, const std::vector<float>& min_max);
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
                        const std::string& detail);
/// Checks a planar block: size == count * channels, count in 1..kMaxChunkSamples, all finite.
void validate_block(const char* what, std::int64_t count, std::size_t channels,
                    const std::vector<float>& data);

}  // namespace db
