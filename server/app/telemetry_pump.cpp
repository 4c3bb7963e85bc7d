#include "server/app/telemetry_pump.hpp"

#include <vector>

#include "server/app/recorder.hpp"
#include "server/app/sample_taps.hpp"
#include "server/stream/stream_hub.hpp"

namespace server::app {

TelemetryPump::TelemetryPump(rt::loop::RigRuntime& runtime, stream::StreamHub& hub, Recorder& recorder,
                             SampleTaps& taps, EventHandler on_event)
    : runtime_(runtime), hub_(hub), recorder_(recorder), taps_(taps), on_event_(std::move(on_event)) {}

TelemetryPump::~TelemetryPump() { stop(); }

void TelemetryPump::start() { thread_ = std::thread([this] { run(); }); }

void TelemetryPump::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void TelemetryPump::run() {
  std::vector<rt::telemetry::Sample> batch(kBatchSamples);
  std::vector<rt::loop::Event> events;  // taken from the loop, not yet handed on (cycle order)
  std::vector<rt::telemetry::Sample> capture;
  while (!stop_) {
    const auto n = runtime_.telemetry().pop_many(batch.data(), batch.size());
    rt::loop::Event e;
    while (runtime_.poll_event(e)) events.push_back(e);
    if (n > 0) {
      hub_.publish(batch.data(), n);
      taps_.feed(batch.data(), n);
    }
    // The recorder and the event handler get samples and events in cycle order: an event after the
    // samples of every cycle up to its own, so a run ends exactly at its end event's cycle however
    // long the backlog. An event of a cycle not drained yet waits for its samples, unless the ring
    // is empty (the loop has then published them, or dropped them when the ring was full).
    std::size_t i = 0, k = 0;
    for (; k < events.size(); ++k) {
      const auto& event = events[k];
      if (n > 0 && event.cycle > batch[n - 1].cycle) break;
      std::size_t j = i;
      while (j < n && batch[j].cycle <= event.cycle) ++j;
      if (j > i) recorder_.add(batch.data() + i, j - i);
      i = j;
      on_event_(event);
    }
    if (i < n) recorder_.add(batch.data() + i, n - i);
    events.erase(events.begin(), events.begin() + static_cast<std::ptrdiff_t>(k));
    rt::telemetry::CaptureInfo info;
    while (runtime_.collect_capture(capture, info)) recorder_.store_capture(capture, info, runtime_.snapshot());
    if (n < batch.size() / 4) std::this_thread::sleep_for(kIdleSleep);
  }
  for (const auto& event : events) on_event_(event);
}

}  // namespace server::app
