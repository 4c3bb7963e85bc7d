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
  std::vector<rt::telemetry::Sample> capture;
  while (!stop_) {
    const auto n = runtime_.telemetry().pop_many(batch.data(), batch.size());
    if (n > 0) {
      hub_.publish(batch.data(), n);
      recorder_.add(batch.data(), n);
      taps_.feed(batch.data(), n);
    }
    rt::loop::Event e;
    while (runtime_.poll_event(e)) on_event_(e);
    rt::telemetry::CaptureInfo info;
    while (runtime_.collect_capture(capture, info)) recorder_.store_capture(capture, info, runtime_.snapshot());
    if (n < batch.size() / 4) std::this_thread::sleep_for(kIdleSleep);
  }
}

}  // namespace server::app
