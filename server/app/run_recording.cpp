#include "server/app/run_recording.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>

#include "db/errors.hpp"
#include "db/store.hpp"
#include "server/app/app_context.hpp"
#include "server/app/errors.hpp"

namespace server::app {

using nlohmann::json;

namespace {
const rt::loop::LiftupOptions kMetricOptions{};
}  // namespace

RunRecording::RunRecording(AppContext& ctx, std::int64_t run_id, std::int64_t started_ns, std::uint64_t command_cycle,
                           std::uint64_t first_cycle, SourcedRequirements requirements)
    : ctx_(ctx),
      run_id_(run_id),
      started_ns_(started_ns),
      command_cycle_(command_cycle),
      first_cycle_(first_cycle),
      requirements_(std::move(requirements)),
      chunk_(rt::telemetry::kChannelCount * kChunkSamples, 0.f),
      storage_failures_at_start_(ctx.store->writer_stats().async_failures) {}

void RunRecording::add(const rt::telemetry::Sample& sample) {
  if (stopped_) return;
  last_cycle_ = sample.cycle;
  if (first_time_s_ < 0) first_time_s_ = sample.time_s;
  if (chunk_count_ == 0) {
    chunk_first_ = next_sample_;
    chunk_t0_ns_ = started_ns_ + static_cast<std::int64_t>(std::llround((sample.time_s - first_time_s_) * 1e9));
  }
  for (std::size_t c = 0; c < rt::telemetry::kChannelCount; ++c)
    chunk_[c * kChunkSamples + chunk_count_] = static_cast<float>(rt::telemetry::channel_value(sample, c));
  ++chunk_count_;
  ++next_sample_;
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
  if (chunk_count_ == kChunkSamples) flush_chunk();
}

void RunRecording::flush_chunk() {
  if (chunk_count_ == 0) return;
  if (budget_full_) {
    ++chunks_dropped_;
    chunk_count_ = 0;
    return;
  }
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
    if (ctx_.store->try_append_chunk(run_id_, std::move(chunk))) ++chunks_written_;
    else ++chunks_dropped_;
  } catch (const db::StorageFull&) {
    // Not a failure of the store: it stopped this recording at the budget and says so on the
    // run, health and the rig state (docs/storage.md, "Budget and retention").
    ++chunks_dropped_;
    budget_full_ = true;
    return;
  } catch (const db::StorageError& e) {
    ++chunks_dropped_;
    storage_failed_ = true;
    end_now("failed", std::string("storage: ") + e.what());
    return;
  } catch (const std::exception& e) {
    ++chunks_dropped_;
    std::cerr << "bc-server: chunk for run " << run_id_ << " not stored: " << e.what() << "\n";
  }
  check_storage();
}

void RunRecording::check_storage() {
  const auto w = ctx_.store->writer_stats();
  if (w.async_failures == storage_failures_at_start_ || storage_failed_) return;
  storage_failed_ = true;
  // The store could not keep one of this run's chunks (the only background writes while it
  // records): the recording has a hole from here on, and more chunks would fail the same way.
  const double at_s = static_cast<double>(chunk_t0_ns_ - started_ns_) * 1e-9;
  end_now("failed", "storage: " + w.last_async_error + "; the recording stopped " + figure(at_s) +
                        " s into the run (earlier chunks that were committed are kept)");
}

void RunRecording::mark_levitating(double loop_time_s) {
  if (first_time_s_ >= 0) levitating_at_s_ = loop_time_s - first_time_s_;
}

void RunRecording::end_at(std::uint64_t cycle, std::string status, std::string detail) {
  if (end_) return;
  end_ = End{cycle, std::move(status), std::move(detail)};
}

void RunRecording::end_now(std::string status, std::string detail) {
  if (!end_) end_ = End{last_cycle_.value_or(first_cycle_), std::move(status), std::move(detail)};
  stopped_ = true;
}

json RunRecording::metrics() const {
  json m = {{"samples", next_sample_},
            {"chunks_written", chunks_written_},
            {"chunks_dropped", chunks_dropped_},
            {"command_cycle", command_cycle_},
            {"first_cycle", first_cycle_}};
  if (last_cycle_) m["last_cycle"] = *last_cycle_;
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

bool RunRecording::close() {
  if (!storage_failed_) flush_chunk();
  const std::string status = end_ ? end_->status : "aborted";
  const std::string detail = end_ ? end_->detail : "";
  try {
    ctx_.store->finish_run(run_id_, status, metrics(), detail);
    return true;
  } catch (const std::exception& e) {
    std::cerr << "bc-server: could not close run " << run_id_ << " (retried): " << e.what() << "\n";
    return false;
  }
}

json RunRecording::stats_json() const {
  return {{"recording", true}, {"samples", next_sample_}, {"chunks_written", chunks_written_},
          {"chunks_dropped", chunks_dropped_}};
}

}  // namespace server::app
