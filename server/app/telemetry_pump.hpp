#pragma once
/// @file
/// The realtime loop's one telemetry consumer, on its own thread. Per pass it
///   1. drains up to kBatchSamples samples from RigRuntime::telemetry() (the loop's SPSC ring) and
///      hands them to the stream hub and the sample taps;
///   2. hands the samples to the recorder and every loop event (state change, trip, touchdown, gain
///      switch) to `on_event` in cycle order: each event after the samples of the cycles up to its
///      own (an event of a cycle whose sample has not been drained waits for the next pass);
///   3. stores every frozen pre-trigger capture (trip, touchdown) through the recorder;
/// and sleeps kIdleSleep when the ring held less than a quarter batch. Nothing here blocks the loop:
/// the loop only sees its ring, which this thread drains whether or not anyone listens.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <thread>

#include "rt/loop/rig_runtime.hpp"

namespace server::stream {
class StreamHub;
}

namespace server::app {

class Recorder;
class SampleTaps;

class TelemetryPump {
 public:
  static constexpr std::size_t kBatchSamples = 4096;
  static constexpr auto kIdleSleep = std::chrono::milliseconds(5);

  using EventHandler = std::function<void(const rt::loop::Event&)>;

  TelemetryPump(rt::loop::RigRuntime& runtime, stream::StreamHub& hub, Recorder& recorder, SampleTaps& taps,
                EventHandler on_event);
  ~TelemetryPump();
  TelemetryPump(const TelemetryPump&) = delete;
  TelemetryPump& operator=(const TelemetryPump&) = delete;

  void start();
  /// Finishes the current pass and joins the thread (idempotent).
  void stop();

 private:
  void run();

  rt::loop::RigRuntime& runtime_;
  stream::StreamHub& hub_;
  Recorder& recorder_;
  SampleTaps& taps_;
  EventHandler on_event_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace server::app
