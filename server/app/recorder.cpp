#include "server/app/recorder.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>

#include "config/loader/machine_config.hpp"
#include "db/store.hpp"
#include "server/app/app_context.hpp"

namespace server::app {

using nlohmann::json;

namespace {
constexpr double kSampleRateHz = 20000.0;
constexpr std::int64_t kCloseRetryNs = 1'000'000'000;
}  // namespace

std::vector<db::ChannelSpec> telemetry_channel_specs() {
  std::vector<db::ChannelSpec> out;
  for (const auto& c : rt::telemetry::channels()) out.push_back({c.name, c.unit});
  return out;
}

Recorder::Recorder(AppContext& ctx) : ctx_(ctx) {}

Recorder::~Recorder() = default;

void Recorder::arm(std::uint64_t from_cycle) {
  std::lock_guard lock(mutex_);
  armed_.emplace();
  armed_->from_cycle = from_cycle;
  armed_->samples.reserve(4096);
}

void Recorder::disarm() {
  std::lock_guard lock(mutex_);
  armed_.reset();
}

std::int64_t Recorder::begin(db::RunStart start, std::uint64_t command_cycle) {
  start.channels = telemetry_channel_specs();
  start.sample_rate_hz = kSampleRateHz;
  start.started_ns = now_ns();
  // The drive limit the lift-up is judged against is the run's model's (machine.json lineage).
  SourcedRequirements requirements;
  try {
    if (start.model_id) {
      requirements = liftup_requirements_for(
          cfg::parse_machine_parameters(ctx_.store->get_model(*start.model_id).parameters), start.model_id);
    } else {
      requirements = liftup_requirements_for(rt::model::MachineParameters{}, std::nullopt);
      requirements.peak_current_source = "rt::model::MachineParameters default drive_current_limit_a (run has no model)";
    }
    const auto run = ctx_.store->begin_run(start);
    std::lock_guard lock(mutex_);
    const std::uint64_t first_cycle = command_cycle + 1;
    open_.push_back(std::make_unique<RunRecording>(ctx_, run.id, run.started_ns, command_cycle, first_cycle,
                                                   std::move(requirements)));
    // What the pump handed over meanwhile, in its order: the new run's part from its first cycle
    // (older runs had their share as it came).
    RunRecording& recording = *open_.back();
    std::optional<Armed> held = std::move(armed_);
    armed_.reset();
    if (held) {
      armed_overflow_ = held->overflow;
      std::size_t e = 0;
      for (const auto& sample : held->samples) {
        for (; e < held->events.size() && held->events[e].cycle < sample.cycle; ++e) apply_event(recording, held->events[e]);
        if (recording.contains(sample.cycle)) recording.add(sample);
      }
      for (; e < held->events.size(); ++e) apply_event(recording, held->events[e]);
    }
    close_complete_locked();
    return run.id;
  } catch (...) {
    disarm();
    throw;
  }
}

void Recorder::add(const rt::telemetry::Sample* samples, std::size_t n) {
  std::lock_guard lock(mutex_);
  for (std::size_t k = 0; k < n; ++k) add_locked(samples[k]);
  close_complete_locked();
}

void Recorder::add_locked(const rt::telemetry::Sample& sample) {
  if (armed_ && sample.cycle >= armed_->from_cycle) {
    if (armed_->samples.size() < kArmedSamples) armed_->samples.push_back(sample);
    else ++armed_->overflow;
  }
  RunRecording* owner = nullptr;
  for (auto it = open_.rbegin(); it != open_.rend(); ++it) {
    if (!(*it)->contains(sample.cycle)) {
      // Past its end cycle: its own samples are all in, even if the ring dropped the last ones.
      if ((*it)->ended() && sample.cycle > (*it)->first_cycle()) (*it)->end_now({}, {});
      continue;
    }
    if (!owner) {
      owner = it->get();
    } else if (!(*it)->ended()) {
      // A newer run owns this cycle, so the older one ended before it began; its end event would
      // have been handed over before this sample: it was lost.
      (*it)->end_now("aborted", "the loop's event that ended this run was not received");
    }
  }
  if (owner) owner->add(sample);
}

void Recorder::on_event(const rt::loop::Event& event) {
  std::lock_guard lock(mutex_);
  on_event_locked(event);
  close_complete_locked();
}

void Recorder::on_event_locked(const rt::loop::Event& e) {
  if (armed_ && e.cycle >= armed_->from_cycle) armed_->events.push_back(e);
  for (auto it = open_.rbegin(); it != open_.rend(); ++it) {
    if ((*it)->contains(e.cycle)) {
      apply_event(**it, e);
      return;
    }
  }
}

void Recorder::apply_event(RunRecording& run, const rt::loop::Event& e) {
  using rt::control::RigState;
  if (!run.contains(e.cycle)) return;
  if (e.kind == rt::loop::EventKind::trip) {
    run.end_at(e.cycle, "failed", std::string("trip: ") + rt::control::to_string(e.cause));
  } else if (e.kind == rt::loop::EventKind::state_changed && e.state == RigState::landed) {
    run.end_at(e.cycle, "completed", "");
  } else if (e.kind == rt::loop::EventKind::state_changed && e.state == RigState::levitating &&
             e.previous == RigState::lifting) {
    run.mark_levitating(e.time_s);
  }
}

void Recorder::close_complete_locked() {
  for (auto it = open_.begin(); it != open_.end();) {
    if (!(*it)->complete()) {
      ++it;
      continue;
    }
    last_stats_ = (*it)->stats_json();
    last_stats_["recording"] = false;
    if (!(*it)->close()) closing_.push_back(std::move(*it));
    it = open_.erase(it);
  }
  if (closing_.empty() && refused_ends_.empty()) return;
  const std::int64_t now = now_ns();
  if (now < next_close_retry_ns_) return;
  next_close_retry_ns_ = now + kCloseRetryNs;
  std::erase_if(closing_, [](const std::unique_ptr<RunRecording>& run) { return run->close(); });
  std::erase_if(refused_ends_, [this](const RunEnd& end) { return store_end(end); });
}

bool Recorder::store_end(const RunEnd& end) {
  try {
    ctx_.store->finish_run(end.run_id, end.status, end.metrics, end.detail);
    return true;
  } catch (const std::exception& e) {
    std::cerr << "bc-server: could not close run " << end.run_id << " (retried): " << e.what() << "\n";
    return false;
  }
}

void Recorder::finish_run(std::int64_t run_id, const std::string& status, const json& metrics, const std::string& detail) {
  RunEnd end{run_id, status, metrics, detail};
  if (store_end(end)) return;
  std::lock_guard lock(mutex_);
  refused_ends_.push_back(std::move(end));
}

void Recorder::finish_all(const std::string& status, const std::string& detail) {
  std::lock_guard lock(mutex_);
  armed_.reset();
  for (auto& run : open_) run->end_now(status, detail);
  next_close_retry_ns_ = 0;
  close_complete_locked();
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
    for (const auto& run : open_)
      if (run->contains(info.trigger_cycle)) c.parent_run_id = run->run_id();
    if (!c.parent_run_id && !open_.empty()) c.parent_run_id = open_.back()->run_id();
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
  if (open_.empty()) return std::nullopt;
  return open_.back()->run_id();
}

std::optional<std::int64_t> Recorder::run_at(std::uint64_t cycle) const {
  std::lock_guard lock(mutex_);
  for (auto it = open_.rbegin(); it != open_.rend(); ++it)
    if ((*it)->contains(cycle)) return (*it)->run_id();
  if (open_.empty()) return std::nullopt;
  return open_.back()->run_id();
}

json Recorder::stats_json() const {
  std::lock_guard lock(mutex_);
  json out = open_.empty() ? last_stats_ : open_.back()->stats_json();
  out["armed_overflow"] = armed_overflow_;
  return out;
}

}  // namespace server::app
