#include "server/app/identification_job.hpp"

#include <algorithm>
#include <chrono>
#include <iostream>
#include <thread>

#include "db/store.hpp"
#include "rt/ident/frf.hpp"
#include "rt/ident/mode_estimate.hpp"
#include "rt/loop/rig_runtime.hpp"
#include "server/app/app_context.hpp"
#include "server/app/gainset_service.hpp"
#include "server/app/identification_service.hpp"
#include "server/app/recorder.hpp"
#include "server/app/sample_taps.hpp"

namespace server::app {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {
constexpr double kProgressEveryS = 0.5;  // wall time between ident_progress messages
constexpr auto kPoll = std::chrono::milliseconds(50);
constexpr auto kOrbitTimeout = std::chrono::seconds(3);

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

JobAbortReason abort_reason_of(rt::excite::AbortReason r) {
  switch (r) {
    case rt::excite::AbortReason::none: return JobAbortReason::none;
    case rt::excite::AbortReason::displacement_envelope: return JobAbortReason::displacement_envelope;
    case rt::excite::AbortReason::current_envelope: return JobAbortReason::current_envelope;
    case rt::excite::AbortReason::requested: return JobAbortReason::requested;
  }
  return JobAbortReason::none;
}
}  // namespace

const char* to_string(JobStatus status) {
  switch (status) {
    case JobStatus::running: return "running";
    case JobStatus::completed: return "completed";
    case JobStatus::aborted: return "aborted";
    case JobStatus::failed: return "failed";
  }
  return "failed";
}

const char* to_string(JobPhase phase) {
  switch (phase) {
    case JobPhase::orbit: return "orbit";
    case JobPhase::sweep: return "sweep";
    case JobPhase::refine: return "refine";
    case JobPhase::estimating: return "estimating";
    case JobPhase::done: return "done";
  }
  return "done";
}

const char* to_string(JobAbortReason reason) {
  switch (reason) {
    case JobAbortReason::none: return "none";
    case JobAbortReason::displacement_envelope: return "displacement_envelope";
    case JobAbortReason::current_envelope: return "current_envelope";
    case JobAbortReason::requested: return "requested";
    case JobAbortReason::rig_left_identifying: return "rig_left_identifying";
  }
  return "none";
}

IdentificationEta eta_of(const IdentificationPass& pass) {
  if (pass.method == rt::ident::ExcitationMethod::multisine) return IdentificationEta(pass.multisine);
  return IdentificationEta(pass.stepped);
}

IdentificationJob::IdentificationJob(AppContext& ctx, const IdentificationRig& rig, IdentificationAnnouncer& announcer,
                                     std::int64_t run_id, IdentificationRequest request, std::string actor)
    : ctx_(ctx),
      rig_(rig),
      announcer_(announcer),
      run_id_(run_id),
      request_(std::move(request)),
      actor_(std::move(actor)),
      shared_(sweep_pass(request_)) {}

bool IdentificationJob::running() const {
  std::lock_guard lock(mutex_);
  return shared_.status == JobStatus::running;
}

JobProgress IdentificationJob::progress() const {
  std::lock_guard lock(mutex_);
  return progress_locked();
}

std::vector<rt::excite::PointRecord> IdentificationJob::points() const {
  std::lock_guard lock(mutex_);
  return shared_.points;
}

JobProgress IdentificationJob::progress_locked(std::optional<JobStatus> final_status) const {
  const Shared& s = shared_;
  JobProgress p;
  p.run_id = run_id_;
  p.status = final_status.value_or(s.status);
  p.phase = s.phase;
  const bool done = p.finished();
  // The refinement pass still to come, until it has begun.
  const bool refinement_ahead = s.phase == JobPhase::orbit || s.phase == JobPhase::sweep;
  const double refine_rig_s = refinement_ahead ? refinement_rig_s_estimate(request_, s.eta) : 0.0;
  p.elapsed_s = s.wall_elapsed_before_s + s.eta.wall_elapsed_s();
  p.time_left_s = done ? 0.0 : s.eta.wall_time_left_s() + refine_rig_s * s.eta.wall_per_rig();
  p.rig_elapsed_s = s.rig_elapsed_before_s + s.eta.rig_elapsed_s();
  p.rig_time_left_s = done ? 0.0 : s.eta.rig_time_left_s() + refine_rig_s;
  p.records_published = static_cast<std::uint32_t>(s.points.size());
  p.records_planned = s.records_planned;
  p.current = s.current;
  p.abort_reason = s.abort_reason;
  p.detail = s.detail;
  return p;
}

void IdentificationJob::announce_progress() { announcer_.progress(progress()); }

void IdentificationJob::run() {
  try {
    const OrbitPeaks orbit = measure_orbit();
    if (sweep(sweep_pass(request_), JobPhase::sweep) && request_.refine_mode && !abort_requested_) refine();
    store_and_announce(evaluate(orbit));
  } catch (const std::exception& e) {
    fail(e.what());
  }
  thread_finished_ = true;
}

OrbitPeaks IdentificationJob::measure_orbit() {
  auto window = std::make_shared<OrbitWindowTap>(static_cast<std::size_t>(kOrbitWindowS / rig_.machine.sample_time_s),
                                                 rig_.runtime->snapshot().cycles,
                                                 static_cast<std::uint8_t>(rt::control::RigState::levitating));
  rig_.taps->add(window);
  const auto deadline = Clock::now() + kOrbitTimeout;
  while (!window->done() && Clock::now() < deadline && !abort_requested_) std::this_thread::sleep_for(kPoll);
  rig_.taps->remove(window.get());
  if (!window->done()) return {};
  const auto peaks = window->peaks_m();
  return {peaks[0], peaks[1], true};
}

bool IdentificationJob::on_pass_progress(const rt::ident::IdentificationProgress& p, const rt::ident::IdentificationSession& session,
                                         const IdentificationPass& pass, double pass_wall_s) {
  std::vector<std::pair<rt::excite::PointRecord, std::uint32_t>> fresh;
  {
    std::lock_guard lock(mutex_);
    Shared& s = shared_;
    const auto have = static_cast<std::uint32_t>(s.points.size()) - s.record_offset;
    for (std::uint32_t i = have; i < p.records_published; ++i) {
      const auto& record = session.record(i);
      fresh.emplace_back(record, s.record_offset + i);
      s.points.push_back(record);
      s.eta.record_finished(static_cast<double>(record.end_sample) * session.sample_time_s());
    }
    s.eta.observe(p.elapsed_s, pass_wall_s);
    if (p.status == rt::excite::RunStatus::running)
      s.current = pass.current(p.records_published);
    else
      s.current.reset();
  }
  for (const auto& [record, index] : fresh) announcer_.point(run_id_, record, index);
  return !abort_requested_.load();
}

bool IdentificationJob::sweep(const IdentificationPass& pass, JobPhase phase) {
  const std::unique_ptr<rt::ident::IdentificationSession> session = pass.session();
  auto last_announced = Clock::now() - std::chrono::seconds(1);
  const auto pass_started = Clock::now();
  {
    std::lock_guard lock(mutex_);
    shared_.phase = phase;
  }
  auto on_progress = [&](const rt::ident::IdentificationProgress& p, const rt::ident::IdentificationSession& s) {
    const bool go_on = on_pass_progress(p, s, pass, seconds_since(pass_started));
    if (seconds_since(last_announced) >= kProgressEveryS) {
      announce_progress();
      last_announced = Clock::now();
    }
    return go_on;
  };
  const auto outcome = rt::ident::run_identification_runtime(*rig_.runtime, *session, on_progress, kPoll);
  rig_time_s_ += outcome.rig_time_s;
  wall_time_s_ += outcome.wall_time_s;
  peak_current_a_ = std::max(peak_current_a_, outcome.peak_current_a);
  if (phase == JobPhase::sweep) distortion_ = outcome.distortion;
  records_.insert(records_.end(), outcome.records.begin(), outcome.records.end());
  {
    std::lock_guard lock(mutex_);
    shared_.record_offset = static_cast<std::uint32_t>(shared_.points.size());
    shared_.current.reset();
  }
  return accept(outcome);
}

bool IdentificationJob::accept(const rt::ident::IdentificationOutcome& o) {
  if (!o.started) {
    outcome_ = JobStatus::failed;
    outcome_detail_ = o.error;
    return false;
  }
  if (!o.stop_detail.empty()) {
    // The rig left identifying (trip, or shutdown): "failed" unless it is still levitating.
    const auto state = rig_.runtime->snapshot().state;
    outcome_ = state == rt::control::RigState::levitating ? JobStatus::aborted : JobStatus::failed;
    outcome_detail_ = o.stop_detail;
    std::lock_guard lock(mutex_);
    shared_.abort_reason = JobAbortReason::rig_left_identifying;
    return false;
  }
  if (o.status == rt::excite::RunStatus::aborted) {
    outcome_ = JobStatus::aborted;
    outcome_detail_ = std::string("excitation aborted: ") + rt::excite::describe(o.abort_at, o.abort_reason);
    std::lock_guard lock(mutex_);
    shared_.abort_reason = abort_reason_of(o.abort_reason);
    return false;
  }
  return true;
}

void IdentificationJob::refine() {
  const auto coarse = rt::ident::estimate_first_mode(rt::ident::estimate_frf(records_).radial);
  if (coarse.coarse_frequency_hz <= 0.0) {
    outcome_detail_ = "refinement skipped: no mode peak found (" + coarse.note + ")";
    return;
  }
  const IdentificationPass pass = refinement_pass(request_, coarse.coarse_frequency_hz, rig_.machine.sample_time_s);
  {
    std::lock_guard lock(mutex_);
    Shared& s = shared_;
    s.rig_elapsed_before_s += s.eta.rig_elapsed_s();
    s.wall_elapsed_before_s += s.eta.wall_elapsed_s();
    s.eta = eta_of(pass);
    s.records_planned = s.record_offset + pass.records_planned();
  }
  sweep(pass, JobPhase::refine);
}

IdentificationEvaluation IdentificationJob::evaluate(const OrbitPeaks& orbit) {
  {
    std::lock_guard lock(mutex_);
    shared_.phase = JobPhase::estimating;
  }
  announce_progress();
  std::optional<rt::control::RadialGainSet> gains;
  std::string gains_note;
  try {
    const auto snap = rig_.runtime->snapshot();
    if (snap.gain_set_id) gains = radial_gain_set_from_record(ctx_.store->get_gain_set(snap.gain_set_id));
  } catch (const std::exception& e) {
    gains_note = e.what();
  }
  auto evaluation = evaluate_identification(records_, rig_.machine, rig_.latency_cycles, gains, orbit);
  evaluation.metrics["rig_time_s"] = rig_time_s_;
  evaluation.metrics["wall_time_s"] = wall_time_s_;
  evaluation.metrics["method"] = rt::ident::to_string(request_.method);
  evaluation.metrics["peak_current_a"] = peak_current_a_;
  evaluation.metrics["nonlinear_distortion"] = distortion_ ? distortion_json(*distortion_) : json(nullptr);
  if (!gains_note.empty()) evaluation.metrics["iso14839_3_note"] = gains_note;
  return evaluation;
}

void IdentificationJob::store_and_announce(IdentificationEvaluation evaluation) {
  if (!evaluation.rows.empty()) ctx_.store->add_frf_points(run_id_, evaluation.rows);
  JobProgress final_progress;
  {
    std::lock_guard lock(mutex_);
    shared_.phase = JobPhase::done;
    shared_.detail = outcome_detail_;
    final_progress = progress_locked(outcome_);  // as it reads once final
  }
  evaluation.metrics["progress"] = announcer_.progress_document(final_progress);
  ctx_.store->finish_run(run_id_, to_string(outcome_), evaluation.metrics, outcome_detail_);
  {
    // Final only once stored: a client that sees it may use the stored run at once (retune).
    std::lock_guard lock(mutex_);
    shared_.status = outcome_;
  }
  ctx_.log_event("run", actor_,
                 {{"action", std::string("identification_") + to_string(outcome_)},
                  {"points", records_.size()},
                  {"detail", outcome_detail_}},
                 run_id_);
  announce_progress();
  announcer_.done(run_id_, outcome_, outcome_detail_, evaluation.metrics);
}

void IdentificationJob::fail(const std::string& why) {
  std::cerr << "bc-server: identification run " << run_id_ << " failed: " << why << "\n";
  if (rig_.recorder) {
    rig_.recorder->finish_run(run_id_, to_string(JobStatus::failed), {{"rig_time_s", rig_time_s_}}, why);
  } else {
    try {
      ctx_.store->finish_run(run_id_, to_string(JobStatus::failed), {{"rig_time_s", rig_time_s_}}, why);
    } catch (const std::exception& e) {
      std::cerr << "bc-server: identification run " << run_id_ << " not closed: " << e.what() << "\n";
    }
  }
  {
    std::lock_guard lock(mutex_);
    shared_.status = JobStatus::failed;
    shared_.phase = JobPhase::done;
    shared_.detail = why;
  }
  announce_progress();
  announcer_.done(run_id_, JobStatus::failed, why, nullptr);
}

}  // namespace server::app
