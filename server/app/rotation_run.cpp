#include "server/app/rotation_run.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>

#include "db/store.hpp"
#include "rt/control/rig_state.hpp"
#include "server/app/app_context.hpp"
#include "server/app/errors.hpp"
#include "server/app/identification_results.hpp"
#include "server/app/recorder.hpp"

namespace server::app {

using nlohmann::json;

namespace {
constexpr std::size_t kRotationChunkSamples = 2000;
constexpr const char* kNames[] = {"x_d_m", "y_d_m", "x_nd_m", "y_nd_m", "i_alpha_d_a", "i_beta_d_a",
                                  "i_alpha_nd_a", "i_beta_nd_a", "rotor_angle_rad"};
constexpr std::size_t kChannels = std::size(kNames);
constexpr double kTwoPi = 2.0 * std::numbers::pi;
}  // namespace

double rotation_record_s(double speed_rpm, int revolutions) { return 60.0 * revolutions / speed_rpm; }

double rotation_record_timeout_s(double speed_rpm, int revolutions) {
  return 1.5 * rotation_record_s(speed_rpm, revolutions) + 1.0;
}

std::vector<db::ChannelSpec> rotation_channel_specs() {
  std::vector<db::ChannelSpec> out;
  for (const char* n : kNames) {
    const std::string name = n;
    out.push_back({name, name.starts_with("i_") ? "A" : name.ends_with("_rad") ? "rad" : "m"});
  }
  return out;
}

RotationRunTap::RotationRunTap(AppContext& ctx, RotationRunSpec spec, Recorder* recorder)
    : ctx_(ctx), spec_(spec), recorder_(recorder), chunk_(kChannels * kRotationChunkSamples) {}

bool RotationRunTap::finished() const {
  std::lock_guard lock(mutex_);
  return phase_ == Phase::done;
}

void RotationRunTap::abort(const std::string& reason) {
  std::lock_guard lock(mutex_);
  if (phase_ != Phase::done) finish_locked("aborted", reason);
}

bool RotationRunTap::on_samples(const rt::telemetry::Sample* samples, std::size_t count) {
  std::lock_guard lock(mutex_);
  const double target_rad_s = spec_.speed_rpm * kTwoPi / 60.0;
  for (std::size_t k = 0; k < count && phase_ != Phase::done; ++k) {
    const auto& s = samples[k];
    if (s.cycle < spec_.from_cycle) continue;
    if (first_time_s_ < 0) first_time_s_ = s.time_s;
    const auto state = static_cast<rt::control::RigState>(s.state);
    const bool rotating = state == rt::control::RigState::rotating;
    if (phase_ != Phase::waiting && !rotating) {
      finish_locked("failed", std::string("rig left rotating (") + rt::control::to_string(state) + ") during the run");
      break;
    }
    if (phase_ == Phase::waiting || phase_ == Phase::settling) {
      if (s.time_s - first_time_s_ > spec_.timeout_s) {
        finish_locked("failed", "speed did not settle within " + std::to_string(spec_.timeout_s) + " s");
        break;
      }
      if (!rotating) continue;
      const bool at_speed = std::abs(s.speed_rad_s - target_rad_s) < 0.03 * target_rad_s;
      if (phase_ == Phase::waiting) phase_ = Phase::settling;
      if (!at_speed) {
        settle_start_s_ = -1.0;
        continue;
      }
      if (settle_start_s_ < 0) settle_start_s_ = s.time_s;
      if (s.time_s - settle_start_s_ < spec_.settle_s) continue;
      phase_ = Phase::recording;
      record_start_s_ = s.time_s;
      last_angle_rad_ = s.rotor_angle_rad;
    }
    if (s.time_s - record_start_s_ > spec_.record_timeout_s) {
      finish_locked("failed", "recorded " + std::to_string(angle_advanced_rad_ / kTwoPi) + " of " +
                                  std::to_string(spec_.revolutions) + " turns within " +
                                  std::to_string(spec_.record_timeout_s) + " s (the rotor turned slower than commanded)");
      break;
    }
    record_locked(s);
    if (angle_advanced_rad_ >= kTwoPi * spec_.revolutions) finish_locked("completed", "");
  }
  return phase_ != Phase::done;
}

void RotationRunTap::record_locked(const rt::telemetry::Sample& s) {
  // The angle wraps at 2π, and samples the pump dropped (telemetry ring full on a loaded machine)
  // leave gaps that can span whole turns: unwrap by the turn count nearest to what the measured
  // speed advances over the gap, Δθ = wrapped + 2π·round((ω·Δt − wrapped)/2π).
  const double wrapped = std::remainder(s.rotor_angle_rad - last_angle_rad_, kTwoPi);  // (−π, π]
  double delta = wrapped;
  if (recorded_ > 0) {
    const double expected = s.speed_rad_s * (s.time_s - last_time_s_);
    delta = wrapped + kTwoPi * std::round((expected - wrapped) / kTwoPi);
    if (s.cycle > last_cycle_ + 1) cycles_missed_ += s.cycle - last_cycle_ - 1;
  }
  angle_advanced_rad_ += std::abs(delta);
  last_angle_rad_ = s.rotor_angle_rad;
  last_time_s_ = s.time_s;
  last_cycle_ = s.cycle;
  const std::complex<double> phasor = std::polar(1.0, -s.rotor_angle_rad);
  for (int c = 0; c < 4; ++c) {
    sync_sum_[c] += s.position_m[c] * phasor;
    position_sum_m_[c] += s.position_m[c];
  }
  phasor_sum_ += phasor;
  speed_sum_rad_s_ += s.speed_rad_s;
  orbit_peak_m_[0] = std::max(orbit_peak_m_[0], std::hypot(s.position_m[0] - s.reference_m[0], s.position_m[1] - s.reference_m[1]));
  orbit_peak_m_[1] = std::max(orbit_peak_m_[1], std::hypot(s.position_m[2] - s.reference_m[2], s.position_m[3] - s.reference_m[3]));
  const double theta_e = rt::loop::electrical_angle(spec_.frame, s.rotor_angle_rad);
  std::array<double, kChannels> v{};
  for (int c = 0; c < 4; ++c) v[c] = s.position_m[c];
  for (int end = 0; end < 2; ++end) {
    const auto ab = rt::loop::dq_to_xy({s.current_meas_dq_a[end][0], s.current_meas_dq_a[end][1]}, theta_e);
    v[4 + 2 * end] = ab.x;
    v[5 + 2 * end] = ab.y;
  }
  v[8] = s.rotor_angle_rad;
  if (chunk_count_ == 0) {
    chunk_first_ = recorded_;
    chunk_t0_ns_ = spec_.run_started_ns + static_cast<std::int64_t>(std::llround((s.time_s - record_start_s_) * 1e9));
  }
  for (std::size_t c = 0; c < kChannels; ++c) chunk_[c * kRotationChunkSamples + chunk_count_] = static_cast<float>(v[c]);
  ++chunk_count_;
  ++recorded_;
  if (chunk_count_ == kRotationChunkSamples) flush_chunk_locked();
}

void RotationRunTap::flush_chunk_locked() {
  if (chunk_count_ == 0) return;
  db::ChunkInput chunk;
  chunk.first_sample = chunk_first_;
  chunk.t0_ns = chunk_t0_ns_;
  chunk.count = static_cast<std::int64_t>(chunk_count_);
  chunk.data.resize(kChannels * chunk_count_);
  for (std::size_t c = 0; c < kChannels; ++c)
    std::copy_n(chunk_.begin() + static_cast<std::ptrdiff_t>(c * kRotationChunkSamples), chunk_count_,
                chunk.data.begin() + static_cast<std::ptrdiff_t>(c * chunk_count_));
  try {
    if (!ctx_.store->try_append_chunk(spec_.run_id, std::move(chunk))) ++chunks_dropped_;
  } catch (const std::exception& e) {
    ++chunks_dropped_;
    std::cerr << "bc-server: rotation run " << spec_.run_id << ": chunk refused: " << e.what() << "\n";
  }
  chunk_count_ = 0;
}

void RotationRunTap::finish_locked(const std::string& status, const std::string& detail) {
  flush_chunk_locked();
  phase_ = Phase::done;
  json metrics = {{"speed_rpm", spec_.speed_rpm}, {"revolutions_requested", spec_.revolutions},
                  {"samples", recorded_}, {"cycles_missed", cycles_missed_}, {"chunks_dropped", chunks_dropped_}};
  if (recorded_ > 0) {
    const double n = static_cast<double>(recorded_);
    std::array<std::complex<double>, 4> sync{};
    for (int c = 0; c < 4; ++c) sync[c] = (2.0 / n) * (sync_sum_[c] - (position_sum_m_[c] / n) * phasor_sum_);
    auto cj = [](std::complex<double> z) { return json::array({z.real(), z.imag()}); };
    metrics["measured_speed_rpm"] = speed_sum_rad_s_ / n * 60.0 / kTwoPi;
    metrics["revolutions"] = angle_advanced_rad_ / kTwoPi;
    // whole turns (the tiny tolerance absorbs the float sum of the last turn's angle steps)
    metrics["revolutions_recorded"] = static_cast<int>(std::floor(angle_advanced_rad_ / kTwoPi + 1e-9));
    metrics["sync_amplitude_m"] = {{"D", std::max(std::abs(sync[0]), std::abs(sync[1]))},
                                   {"ND", std::max(std::abs(sync[2]), std::abs(sync[3]))}};
    metrics["sync"] = {{"D", {{"x", cj(sync[0])}, {"y", cj(sync[1])}}}, {"ND", {{"x", cj(sync[2])}, {"y", cj(sync[3])}}}};
    metrics["orbit_peak_m"] = {{"D", orbit_peak_m_[0]}, {"ND", orbit_peak_m_[1]}};
    metrics["iso14839_2"] = iso14839_2_json({orbit_peak_m_[0], orbit_peak_m_[1], true}, spec_.min_clearance_m);
  }
  if (recorder_) {
    recorder_->finish_run(spec_.run_id, status, metrics, detail);  // kept and retried if the store refuses it
  } else {
    try {
      ctx_.store->finish_run(spec_.run_id, status, metrics, detail);
    } catch (const std::exception& e) {
      std::cerr << "bc-server: rotation run " << spec_.run_id << " not closed: " << e.what() << "\n";
    }
  }
  ctx_.log_event("run", "server", {{"action", "rotation_" + status}, {"speed_rpm", spec_.speed_rpm}, {"detail", detail}},
                 spec_.run_id);
}

RotationRuns::RotationRuns(AppContext& ctx, SampleTaps& taps, double sample_time_s, double min_clearance_m,
                           rt::loop::LevitationFrame frame, Recorder* recorder)
    : ctx_(ctx),
      taps_(taps),
      sample_time_s_(sample_time_s),
      min_clearance_m_(min_clearance_m),
      frame_(frame),
      recorder_(recorder) {}

void RotationRuns::check(const RotationRequest& request, double max_speed_rpm) {
  const double speed_rpm = request.speed_rpm;
  if (speed_rpm > max_speed_rpm)
    throw FieldError("speed_rpm", figure(speed_rpm), "is above the maximum speed " + figure(max_speed_rpm) + " r/min");
  if (speed_rpm == 0.0) return;
  // The bound keeps a slow run with many turns from recording for minutes.
  const double record_s = rotation_record_s(speed_rpm, request.revolutions);
  if (record_s > kMaxRotationRecordS)
    throw FieldError("revolutions", std::to_string(request.revolutions),
                     "is too many: at " + figure(speed_rpm) + " r/min these turns take " + figure(record_s) +
                         " s to record, above the " + figure(kMaxRotationRecordS) + " s limit: at most " +
                         std::to_string(static_cast<int>(kMaxRotationRecordS * speed_rpm / 60.0)) +
                         " turns at this speed");
}

std::int64_t RotationRuns::begin(const RotationRequest& request, const Context& context) {
  end("speed changed");
  // The rotation run: its own channels (orbit, αβ currents), recorded by a tap on the pump.
  db::RunStart start;
  start.kind = "rotation";
  if (context.gain_set_id) start.gain_set_id = context.gain_set_id;
  start.parent_run_id = context.parent_run_id;
  RotationRunSpec spec;
  spec.speed_rpm = request.speed_rpm;
  spec.revolutions = request.revolutions;
  spec.record_timeout_s = rotation_record_timeout_s(request.speed_rpm, request.revolutions);
  start.config = {{"rig", context.rig},
                  {"speed_rpm", request.speed_rpm},
                  {"revolutions", request.revolutions},
                  {"settle_s", spec.settle_s},
                  {"timeout_s", spec.timeout_s},
                  {"record_timeout_s", spec.record_timeout_s},
                  {"actor", context.actor}};
  start.software_version = kSoftwareVersion;
  start.channels = rotation_channel_specs();
  start.sample_rate_hz = 1.0 / sample_time_s_;
  const auto run = ctx_.store->begin_run(start);
  spec.run_id = run.id;
  spec.run_started_ns = run.started_ns;
  spec.min_clearance_m = min_clearance_m_;
  spec.sample_rate_hz = start.sample_rate_hz;
  spec.frame = frame_;
  spec.from_cycle = context.from_cycle;
  auto tap = std::make_shared<RotationRunTap>(ctx_, spec, recorder_);
  {
    std::lock_guard lock(mutex_);
    open_ = tap;
  }
  taps_.add(tap);
  return run.id;
}

void RotationRuns::end(const std::string& reason) {
  std::shared_ptr<RotationRunTap> tap;
  {
    std::lock_guard lock(mutex_);
    tap = std::move(open_);
  }
  if (!tap) return;
  tap->abort(reason);
  taps_.remove(tap.get());
}

}  // namespace server::app
