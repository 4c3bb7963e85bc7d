#include "server/app/recorder.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>

#include "db/errors.hpp"
#include "config/loader/machine_config.hpp"
#include "db/store.hpp"
#include "server/app/app_context.hpp"
#include "server/app/errors.hpp"

namespace server::app {

using nlohmann::json;

namespace {
constexpr double kSampleRateHz = 20000.0;
const rt::loop::LiftupOptions kMetricOptions{};
}  // namespace

std::vector<db::ChannelSpec> telemetry_channel_specs() {
  std::vector<db::ChannelSpec> out;
  for (const auto& c : rt::telemetry::channels()) out.push_back({c.name, c.unit});
  return out;
}

Recorder::Recorder(AppContext& ctx) : ctx_(ctx) {}

std::int64_t Recorder::begin(db::RunStart start) {
  std::lock_guard lock(mutex_);
  if (run_id_) throw Busy("run " + std::to_string(*run_id_) + " is still recording");
  start.channels = telemetry_channel_specs();
  start.sample_rate_hz = kSampleRateHz;
  start.started_ns = now_ns();
  // The drive limit the lift-up is judged against is the run's model's (machine.json lineage).
  SourcedRequirements requirements;
  if (start.model_id) {
    requirements = liftup_requirements_for(
        cfg::parse_machine_parameters(ctx_.store->get_model(*start.model_id).parameters), start.model_id);
  } else {
    requirements = liftup_requirements_for(rt::model::MachineParameters{}, std::nullopt);
    requirements.peak_current_source = "rt::model::MachineParameters default drive_current_limit_a (run has no model)";
  }
  const auto run = ctx_.store->begin_run(start);
  requirements_ = std::move(requirements);
  run_id_ = run.id;
  started_ns_ = run.started_ns;
  first_time_s_ = -1.0;
  next_sample_ = 0;
  chunk_.assign(rt::telemetry::kChannelCount * kChunkSamples, 0.f);
  chunk_count_ = 0;
  chunks_written_ = chunks_dropped_ = 0;
  traces_ = {};
  levitating_at_s_.reset();
  return run.id;
}

void Recorder::add(const rt::telemetry::Sample* samples, std::size_t n) {
  std::lock_guard lock(mutex_);
  if (!run_id_) return;
  const std::size_t channels = rt::telemetry::kChannelCount;
  for (std::size_t s = 0; s < n; ++s) {
    const auto& sample = samples[s];
    if (first_time_s_ < 0) first_time_s_ = sample.time_s;
    if (chunk_count_ == 0) {
      chunk_first_ = next_sample_;
      chunk_t0_ns_ = started_ns_ + static_cast<std::int64_t>(std::llround((sample.time_s - first_time_s_) * 1e9));
    }
    for (std::size_t c = 0; c < channels; ++c)
      chunk_[c * kChunkSamples + chunk_count_] = static_cast<float>(rt::telemetry::channel_value(sample, c));
    ++chunk_count_;
    ++next_sample_;
    if (chunk_count_ == kChunkSamples) flush_chunk_locked();
    const double t = sample.time_s - first_time_s_;
    if (t <= kMetricOptions.duration_s) {
      traces_.time_s.push_back(t);
      for (int i = 0; i < 4; ++i) traces_.position_m[i].push_back(sample.position_m[i]);
      for (int e = 0; e < 2; ++e)
        for (int k = 0; k < 2; ++k) {
          traces_.current_dq_a[e][k].push_back(sample.current_meas_dq_a[e][k]);
          traces_.current_ref_dq_a[e][k].push_back(sample.current_ref_dq_a[e][k]);
        }
      traces_.state.push_back(sample.state);
    }
  }
}

void Recorder::flush_chunk_locked() {
  if (!run_id_ || chunk_count_ == 0) return;
  db::ChunkInput chunk;
  chunk.first_sample = chunk_first_;
  chunk.t0_ns = chunk_t0_ns_;
  chunk.count = static_cast<std::int64_t>(chunk_count_);
  const std::size_t channels = rt::telemetry::kChannelCount;
  chunk.data.resize(channels * chunk_count_);
  for (std::size_t c = 0; c < channels; ++c)
    std::copy_n(chunk_.begin() + static_cast<std::ptrdiff_t>(c * kChunkSamples), chunk_count_,
                chunk.data.begin() + static_cast<std::ptrdiff_t>(c * chunk_count_));
  chunk_count_ = 0;
  try {
    if (ctx_.store->try_append_chunk(*run_id_, std::move(chunk))) ++chunks_written_;
    else ++chunks_dropped_;
  } catch (const std::exception& e) {
    ++chunks_dropped_;
    std::cerr << "bc-server: chunk for run " << *run_id_ << " not stored: " << e.what() << "\n";
  }
}

void Recorder::mark_levitating(double loop_time_s) {
  std::lock_guard lock(mutex_);
  if (run_id_ && first_time_s_ >= 0) levitating_at_s_ = loop_time_s - first_time_s_;
}

json Recorder::metrics_locked() {
  json m = {{"samples", next_sample_}, {"chunks_written", chunks_written_}, {"chunks_dropped", chunks_dropped_}};
  if (levitating_at_s_) m["levitating_after_s"] = *levitating_at_s_;
  if (traces_.time_s.size() > 100) {
    rt::loop::LiftupResult result;
    result.reached_levitation = levitating_at_s_.has_value();
    rt::loop::compute_liftup_metrics(traces_, kMetricOptions, requirements_.limits, result);
    json ends = json::array();
    for (const auto& e : result.ends)
      ends.push_back({{"overshoot_m", e.overshoot_m},
                      {"settling_time_s", e.settling_time_s},
                      {"peak_current_a", e.peak_current_a},
                      {"steady_rms_current_a", e.steady_rms_current_a},
                      {"final_error_m", e.final_error_m}});
    m["liftup"] = {{"ends", ends}, {"pass", result.pass}, {"failures", result.failures},
                   {"requirements", requirements_json(requirements_, result)},
                   {"window_s", traces_.time_s.back()}};
  }
  return m;
}

void Recorder::finish(const std::string& status, const std::string& detail) {
  std::lock_guard lock(mutex_);
  if (!run_id_) return;
  flush_chunk_locked();
  const auto id = *run_id_;
  try {
    ctx_.store->finish_run(id, status, metrics_locked(), detail);
  } catch (const std::exception& e) {
    std::cerr << "bc-server: could not close run " << id << ": " << e.what() << "\n";
  }
  run_id_.reset();
  chunk_.clear();
  chunk_.shrink_to_fit();
  traces_ = {};
}

void Recorder::store_capture(const std::vector<rt::telemetry::Sample>& samples, const rt::telemetry::CaptureInfo& info,
                             const rt::loop::RuntimeSnapshot& snapshot) {
  if (samples.empty()) return;
  db::CaptureInput c;
  c.kind = info.cause == rt::telemetry::TriggerCause::backup_contact ? "touchdown" : "trip";
  const std::int64_t now = now_ns();
  // Loop time → wall time: the newest sample is about "now".
  const double newest = samples.back().time_s;
  auto wall = [&](double t) { return now - static_cast<std::int64_t>(std::llround((newest - t) * 1e9)); };
  c.trigger_ns = wall(info.trigger_time_s);
  c.t0_ns = wall(samples.front().time_s);
  c.cause = info.cause == rt::telemetry::TriggerCause::trip ? rt::control::to_string(snapshot.last_trip_cause)
                                                            : rt::telemetry::to_string(info.cause);
  c.actor = "loop";
  {
    std::lock_guard lock(mutex_);
    c.parent_run_id = run_id_;
  }
  if (snapshot.gain_set_id) c.gain_set_id = snapshot.gain_set_id;
  c.software_version = kSoftwareVersion;
  c.channels = telemetry_channel_specs();
  c.sample_rate_hz = kSampleRateHz;
  c.count = static_cast<std::int64_t>(samples.size());
  const std::size_t channels = rt::telemetry::kChannelCount;
  c.data.resize(channels * samples.size());
  for (std::size_t ch = 0; ch < channels; ++ch)
    for (std::size_t s = 0; s < samples.size(); ++s)
      c.data[ch * samples.size() + s] = static_cast<float>(rt::telemetry::channel_value(samples[s], ch));
  c.details = {{"trigger_cycle", info.trigger_cycle}, {"pre_samples", info.pre_samples},
               {"post_samples", info.post_samples}, {"sequence", info.sequence}};
  try {
    const auto r = ctx_.store->store_capture(c);
    ctx_.log_event("run", "loop", {{"action", "capture_stored"}, {"kind", c.kind}, {"cause", c.cause},
                                   {"touchdown_count", r.touchdown_count}}, r.run_id);
  } catch (const std::exception& e) {
    std::cerr << "bc-server: capture not stored: " << e.what() << "\n";
  }
}

std::optional<std::int64_t> Recorder::recording_run_id() const {
  std::lock_guard lock(mutex_);
  return run_id_;
}

json Recorder::stats_json() const {
  std::lock_guard lock(mutex_);
  return {{"recording", run_id_.has_value()}, {"samples", next_sample_},
          {"chunks_written", chunks_written_}, {"chunks_dropped", chunks_dropped_}};
}

}  // namespace server::app
