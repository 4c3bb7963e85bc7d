#pragma once
/// @file
/// Records full-rate loop telemetry of a rig run into the store: every channel of
/// rt::telemetry::Sample as float32, in chunks of 100 ms (2000 samples at 20 kHz), queued with
/// Store::try_append_chunk so the telemetry pump never blocks (a chunk the writer cannot take is
/// counted as dropped and reported in the run's metrics). Lift-up metrics (rt::loop) are computed
/// from the first 0.8 s after the lift command. Trip/touchdown captures become their own runs.
/// Thread-safe: begin/finish on I/O threads, add/store_capture on the pump thread.

#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "db/records.hpp"
#include "rt/loop/liftup.hpp"
#include "server/app/liftup_requirements.hpp"
#include "rt/telemetry/pretrigger_recorder.hpp"
#include "rt/telemetry/sample.hpp"

namespace server::app {

struct AppContext;

inline constexpr std::size_t kChunkSamples = 2000;

/// Channel specs of a recorded run: every telemetry channel.
std::vector<db::ChannelSpec> telemetry_channel_specs();

class Recorder {
 public:
  explicit Recorder(AppContext& ctx);
  /// Begins a run (channels and rate filled in); throws Busy if one is recording.
  std::int64_t begin(db::RunStart start);
  void add(const rt::telemetry::Sample* samples, std::size_t n);
  void mark_levitating(double loop_time_s);
  /// Writes the partial chunk and closes the run (no-op when none is open).
  void finish(const std::string& status, const std::string& detail);
  void store_capture(const std::vector<rt::telemetry::Sample>& samples, const rt::telemetry::CaptureInfo& info,
                     const rt::loop::RuntimeSnapshot& snapshot);
  std::optional<std::int64_t> recording_run_id() const;
  nlohmann::json stats_json() const;

 private:
  void flush_chunk_locked();
  nlohmann::json metrics_locked();

  AppContext& ctx_;
  mutable std::mutex mutex_;
  std::optional<std::int64_t> run_id_;
  std::int64_t started_ns_ = 0;
  double first_time_s_ = -1.0;
  std::int64_t next_sample_ = 0;
  std::vector<float> chunk_;  // planar, channels × kChunkSamples
  std::size_t chunk_count_ = 0;
  std::int64_t chunk_first_ = 0;
  std::int64_t chunk_t0_ns_ = 0;
  std::uint64_t chunks_written_ = 0, chunks_dropped_ = 0;
  rt::loop::LiftupTraces traces_;
  SourcedRequirements requirements_;  ///< limits of the run's model (drive limit) + defaults
  std::optional<double> levitating_at_s_;
};

}  // namespace server::app
