#pragma once
/// @file
/// One rig lift-up run being recorded: the loop's samples from its first cycle (the cycle after the
/// lift command) to its end cycle (the trip or landing that ends it), every channel as float32 in
/// planar chunks of kChunkSamples queued with Store::try_append_chunk (never blocks; a chunk the
/// writer cannot take is counted in `chunks_dropped`), the lift-up traces of its first 0.8 s, and
/// its closing with metrics. Not thread-safe: the Recorder serialises every call.
///
/// A storage failure of one of its chunks in the background (a full disk) ends the run `failed`
/// with the store's reason at once: later samples are not offered to a store that cannot keep them,
/// and the run never claims `completed` with a hole in it.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rt/loop/liftup.hpp"
#include "rt/telemetry/sample.hpp"
#include "server/app/liftup_requirements.hpp"

namespace server::app {

struct AppContext;

inline constexpr std::size_t kChunkSamples = 2000;

class RunRecording {
 public:
  /// `first_cycle`: the loop cycle of the run's first sample; `command_cycle`: the cycle at whose
  /// end the lift command was applied (both stored in the metrics).
  RunRecording(AppContext& ctx, std::int64_t run_id, std::int64_t started_ns, std::uint64_t command_cycle,
               std::uint64_t first_cycle, SourcedRequirements requirements);

  std::int64_t run_id() const { return run_id_; }
  std::uint64_t first_cycle() const { return first_cycle_; }
  /// Whether the sample or event of `cycle` belongs to this run.
  bool contains(std::uint64_t cycle) const { return cycle >= first_cycle_ && (!end_ || cycle <= end_->cycle); }
  bool ended() const { return end_.has_value(); }
  /// Every sample up to the end cycle has been added (or the run stopped early): ready to close.
  bool complete() const { return stopped_ || (end_ && last_cycle_ && *last_cycle_ >= end_->cycle); }

  /// Adds one sample whose cycle the run contains.
  void add(const rt::telemetry::Sample& sample);
  void mark_levitating(double loop_time_s);
  /// The run ends with the sample of `cycle` (inclusive), with this status. The first end wins.
  void end_at(std::uint64_t cycle, std::string status, std::string detail);
  /// Ends it now (shutdown, a lost end event, its end cycle passed): samples after this are not its
  /// own. An end already known keeps its status.
  void end_now(std::string status, std::string detail);

  /// Writes the partial chunk and stores the final status and metrics. False if the store refused
  /// the final write (a full disk): the caller retries later; the samples stay queued as they are.
  bool close();

  nlohmann::json stats_json() const;

 private:
  struct End {
    std::uint64_t cycle;
    std::string status;
    std::string detail;
  };
  void flush_chunk();
  void check_storage();
  nlohmann::json metrics() const;

  AppContext& ctx_;
  std::int64_t run_id_;
  std::int64_t started_ns_;
  std::uint64_t command_cycle_;
  std::uint64_t first_cycle_;
  SourcedRequirements requirements_;
  std::optional<End> end_;
  bool stopped_ = false;         ///< takes no more samples (its end passed, storage failure, shutdown)
  bool storage_failed_ = false;  ///< the store lost one of its chunks: no more are offered
  /// The store ended this run's samples at the storage budget (db::StorageFull): the run goes on
  /// to its normal end with the samples that fitted; later chunks are counted as dropped.
  bool budget_full_ = false;
  std::optional<std::uint64_t> last_cycle_;
  double first_time_s_ = -1.0;
  std::int64_t next_sample_ = 0;
  std::vector<float> chunk_;  // planar, channels × kChunkSamples
  std::size_t chunk_count_ = 0;
  std::int64_t chunk_first_ = 0;
  std::int64_t chunk_t0_ns_ = 0;
  std::uint64_t chunks_written_ = 0, chunks_dropped_ = 0;
  std::uint64_t storage_failures_at_start_ = 0;  ///< the store's background failure count when the run began
  rt::loop::LiftupTraces traces_;
  std::optional<double> levitating_at_s_;
};

}  // namespace server::app
