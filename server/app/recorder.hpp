#pragma once
/// @file
/// Records the rig's lift-up runs from the loop's telemetry, each exactly over its own cycles.
///
/// A lift-up is recorded in three steps, so that a refused lift stores nothing and an accepted one
/// starts at its command, however far behind the telemetry pump is:
///   1. `arm(cycle)` before the lift is sent: samples and events from `cycle` on are held in memory
///      (bounded: kArmedSamples; more are counted, not held);
///   2. the loop answers; `begin(start, command_cycle)` if it accepted: the run is stored and takes
///      the held samples from command_cycle + 1 (the first cycle the rotor lifts) on;
///      `disarm()` if it refused: what was held is dropped, nothing was stored.
///   3. the run ends with the loop's trip (`failed`, cause) or landing (`completed`) event of a
///      cycle inside it, once every sample up to that cycle has been added.
/// The pump hands samples and events in cycle order (telemetry_pump.hpp), so a run never takes a
/// sample after its end nor misses its own end event. An older run whose end is still in the
/// pump's backlog when the next lift begins stays open beside the new one until then.
/// Trip/touchdown captures become their own runs. Thread-safe: arm/begin/disarm on I/O threads,
/// add/on_event/store_capture on the pump thread, finish_all at shutdown.

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "db/records.hpp"
#include "rt/loop/commands.hpp"
#include "rt/loop/rig_loop.hpp"
#include "rt/telemetry/pretrigger_recorder.hpp"
#include "rt/telemetry/sample.hpp"
#include "server/app/run_recording.hpp"

namespace server::app {

struct AppContext;

/// Channel specs of a recorded run: every telemetry channel.
std::vector<db::ChannelSpec> telemetry_channel_specs();

class Recorder {
 public:
  /// Samples held between arm and begin: 2 s at 20 kHz, far above the loop's answer time (one cycle
  /// once it runs) plus the store's begin_run. Beyond it the newest are counted in `armed_overflow`.
  static constexpr std::size_t kArmedSamples = 40'000;

  explicit Recorder(AppContext& ctx);
  ~Recorder();

  void arm(std::uint64_t from_cycle);
  void disarm();
  /// Stores the run (channels and rate filled in) and starts it at command_cycle + 1 with what arm()
  /// held. Throws db errors from begin_run (then nothing is recording).
  std::int64_t begin(db::RunStart start, std::uint64_t command_cycle);
  void add(const rt::telemetry::Sample* samples, std::size_t n);
  /// A loop event, after every sample of cycles up to its own: ends or marks the run it falls in.
  void on_event(const rt::loop::Event& event);
  /// Closes every open run now with this status (shutdown); retries closes the store refused.
  void finish_all(const std::string& status, const std::string& detail);
  /// Stores the end of a run another service records (rotation, identification). When the store
  /// refuses it (a full disk), the end is kept and retried with the recorder's own refused closes,
  /// so the run does not stay `running` once the store can write again. Never throws.
  void finish_run(std::int64_t run_id, const std::string& status, const nlohmann::json& metrics,
                  const std::string& detail);
  void store_capture(const std::vector<rt::telemetry::Sample>& samples, const rt::telemetry::CaptureInfo& info,
                     const rt::loop::RuntimeSnapshot& snapshot);
  /// The newest open run.
  std::optional<std::int64_t> recording_run_id() const;
  /// The open run whose cycles include `cycle` (an event's run), else the newest.
  std::optional<std::int64_t> run_at(std::uint64_t cycle) const;
  nlohmann::json stats_json() const;

 private:
  struct Armed {
    std::uint64_t from_cycle = 0;
    std::vector<rt::telemetry::Sample> samples;
    std::vector<rt::loop::Event> events;
    std::uint64_t overflow = 0;
  };
  struct RunEnd {
    std::int64_t run_id = 0;
    std::string status;
    nlohmann::json metrics;
    std::string detail;
  };
  void add_locked(const rt::telemetry::Sample& sample);
  void on_event_locked(const rt::loop::Event& event);
  /// What a loop event means for one run: its end (trip, landing) or its levitation mark.
  static void apply_event(RunRecording& run, const rt::loop::Event& event);
  /// Closes the complete runs (and retries refused closes, at most once a second).
  void close_complete_locked();
  /// finish_run's one attempt; false (and said on stderr) when the store refused it.
  bool store_end(const RunEnd& end);

  AppContext& ctx_;
  mutable std::mutex mutex_;
  std::optional<Armed> armed_;
  std::vector<std::unique_ptr<RunRecording>> open_;     ///< oldest first
  std::vector<std::unique_ptr<RunRecording>> closing_;  ///< ended; the store refused the final write
  std::vector<RunEnd> refused_ends_;  ///< finish_run's ends the store refused
  std::int64_t next_close_retry_ns_ = 0;
  nlohmann::json last_stats_ = {{"recording", false}, {"samples", 0}, {"chunks_written", 0}, {"chunks_dropped", 0}};
  std::uint64_t armed_overflow_ = 0;
};

}  // namespace server::app
