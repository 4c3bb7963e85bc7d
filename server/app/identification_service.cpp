#include "server/app/identification_service.hpp"

#include <chrono>
#include <iostream>

#include "db/errors.hpp"
#include "db/store.hpp"
#include "rt/ident/frf.hpp"
#include "rt/ident/identification_run.hpp"
#include "rt/ident/mode_estimate.hpp"
#include "rt/loop/rig_runtime.hpp"
#include "server/api/gainset_service.hpp"
#include "server/api/model_service.hpp"
#include "server/app/app_context.hpp"
#include "server/app/identification_plan.hpp"
#include "server/app/identification_progress.hpp"
#include "server/app/identification_results.hpp"
#include "server/app/identification_sample_tap.hpp"
#include "server/http/problem.hpp"
#include "server/stream/stream_hub.hpp"

namespace server::app {

using nlohmann::json;
using http::ApiError;
using Clock = std::chrono::steady_clock;

namespace {
constexpr double kOrbitWindowS = 0.25;        // levitation orbit before the excitation (ISO 14839-2)
constexpr double kProgressEveryS = 0.5;       // wall time between ident_progress messages
constexpr auto kPoll = std::chrono::milliseconds(50);
constexpr int kRefinePoints = 21;             // dense band of the refinement pass (docs/ident.md)
constexpr double kRefineBandFraction = 0.08;  // ±8 % around the coarse mode

/// API names of the abort reasons (docs/api.md).
const char* abort_reason_name(rt::excite::AbortReason r) {
  switch (r) {
    case rt::excite::AbortReason::none: return "none";
    case rt::excite::AbortReason::displacement_envelope: return "displacement_envelope";
    case rt::excite::AbortReason::current_envelope: return "current_envelope";
    case rt::excite::AbortReason::requested: return "requested";
  }
  return "none";
}

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

db::RunRecord identification_run(const AppContext& ctx, std::int64_t run_id) {
  auto run = ctx.store->get_run(run_id);  // db::NotFound → 404
  if (run.kind != "identification")
    throw ApiError(404, "run " + std::to_string(run_id) + " is a " + run.kind + " run, not an identification");
  return run;
}
}  // namespace

struct IdentificationService::Job {
  std::int64_t run_id = 0;
  IdentificationRequest request;
  std::string actor;
  IdentificationEta eta;
  std::uint32_t records_planned = 0;     // including the refinement pass once known
  std::uint32_t record_offset = 0;      // records of earlier passes (refine)
  std::vector<json> points;             // live form, publication order
  std::string status = "running";       // running | completed | aborted | failed
  std::string phase = "orbit";          // orbit | sweep | refine | estimating | done
  std::string abort_reason = "none";
  std::string detail;
  json current = nullptr;               // {input, frequency_hz} of the point in progress
  std::atomic<bool> abort_requested{false};
  std::atomic<bool> thread_finished{false};  // run_job has returned (its thread only needs joining)
  Clock::time_point started = Clock::now();
  double rig_elapsed_before_s = 0.0;    // rig time of earlier passes
  double wall_elapsed_before_s = 0.0;

  Job(IdentificationRequest r, std::string a)
      : request(std::move(r)), actor(std::move(a)), eta(request.schedule),
        records_planned(static_cast<std::uint32_t>(request.schedule.point_count * request.schedule.input_count)) {}
};

IdentificationService::IdentificationService(AppContext& ctx, IdentificationRig rig) : ctx_(ctx), rig_(std::move(rig)) {}

IdentificationService::~IdentificationService() { stop(); }

bool IdentificationService::running() const {
  std::lock_guard lock(mutex_);
  return job_ && job_->status == "running";
}

void IdentificationService::stop() {
  std::thread t;
  {
    std::lock_guard lock(mutex_);
    stopped_ = true;
    if (job_) job_->abort_requested = true;
    t = std::move(thread_);
  }
  if (t.joinable()) t.join();
}

json IdentificationService::start(const json& body, const std::string& actor) {
  IdentificationRequest request = parse_identification_request(body, rig_.machine);
  const auto refuse_if_busy = [&] {
    if (stopped_) throw ApiError(503, "the rig is shutting down");
    if (job_ && job_->status == "running")
      throw ApiError(409, "identification run " + std::to_string(job_->run_id) + " is still running (one at a time)");
  };
  std::thread finishing;
  {
    std::lock_guard lock(mutex_);
    refuse_if_busy();
    if (job_ && !job_->thread_finished) finishing = std::move(thread_);
  }
  // The previous run's status is final (a client polling it may start the next one at once); its
  // thread is only storing and announcing the result, which takes milliseconds. Joined unlocked: it
  // takes the mutex to announce.
  if (finishing.joinable()) finishing.join();
  std::lock_guard lock(mutex_);
  refuse_if_busy();  // a concurrent start may have won meanwhile
  const auto snap = rig_.runtime->snapshot();
  if (snap.state != rt::control::RigState::levitating)
    throw ApiError(409, std::string("identification needs a levitating rotor (rig is ") + rt::control::to_string(snap.state) + ")");
  if (thread_.joinable()) thread_.join();  // the previous job's thread has returned: joins at once

  auto job = std::make_shared<Job>(std::move(request), actor);
  db::RunStart start;
  start.kind = "identification";
  // A run's gain set must be designed on the run's model (store rule): the gain set's model then.
  if (snap.gain_set_id) {
    start.gain_set_id = snap.gain_set_id;
    start.model_id = ctx_.store->get_gain_set(snap.gain_set_id).model_id;
  } else {
    start.model_id = current_model(ctx_).record.id;
  }
  start.parent_run_id = rig_.recording_run_id ? rig_.recording_run_id() : std::nullopt;
  start.config = {{"plan", plan_json(job->request.plan, job->request.refine_mode)},
                  {"actor", actor},
                  {"rig", ctx_.config.rig},
                  {"rig_clock", ctx_.config.rig_clock},
                  {"latency_cycles", rig_.latency_cycles}};
  start.software_version = kSoftwareVersion;
  const auto run = ctx_.store->begin_run(start);
  job->run_id = run.id;
  job_ = job;
  ctx_.log_event("run", actor, {{"action", "identification_started"}, {"records_planned", job->records_planned}}, run.id);
  thread_ = std::thread([this, job] { run_job(job); });

  json frequencies = json::array();
  for (int k = 0; k < job->request.schedule.point_count; ++k) frequencies.push_back(job->request.schedule.points[k].frequency_hz);
  json out = progress_json_locked(*job);
  out["frequencies_hz"] = frequencies;
  out["inputs"] = start.config["plan"]["inputs"];
  out["parent_run_id"] = start.parent_run_id ? json(*start.parent_run_id) : json(nullptr);
  out["nominal_s"] = job->eta.nominal_total_s();
  return out;
}

json IdentificationService::progress_json_locked(const Job& job, const std::string* final_status) const {
  const auto published = static_cast<std::uint32_t>(job.points.size());
  const std::string& status = final_status ? *final_status : job.status;
  const bool done = status != "running";
  const double elapsed = job.wall_elapsed_before_s + job.eta.wall_elapsed_s();
  // Refinement pass still to come: 21 points per input near the mode (assumed at 0.8·f_max until the
  // sweep finds it), each as long as the sweep's measured points at that frequency.
  double refine_rig_s = 0.0;
  if (job.request.refine_mode && job.phase != "refine" && job.phase != "estimating" && job.phase != "done") {
    const double f_guess = 0.8 * job.request.plan.stop_hz;
    refine_rig_s = kRefinePoints * job.request.schedule.input_count * job.eta.point_s_near(f_guess);
  }
  const double left = done ? 0.0 : job.eta.wall_time_left_s() + refine_rig_s * job.eta.wall_per_rig();
  const double rig_elapsed = job.rig_elapsed_before_s + job.eta.rig_elapsed_s();
  const double rig_left = done ? 0.0 : job.eta.rig_time_left_s() + refine_rig_s;
  return {{"run_id", job.run_id},
          {"status", status},
          {"phase", job.phase},
          {"fraction", done ? 1.0 : (elapsed + left > 0 ? elapsed / (elapsed + left) : 0.0)},
          {"elapsed_s", elapsed},
          {"time_left_s", left},
          {"planned_s", elapsed + left},
          {"rig_elapsed_s", rig_elapsed},
          {"rig_time_left_s", rig_left},
          {"planned_rig_s", rig_elapsed + rig_left},
          {"records_published", published},
          {"records_planned", job.records_planned},
          {"current", job.current},
          {"abort_reason", job.abort_reason},
          {"detail", job.detail}};
}

json IdentificationService::status(std::int64_t run_id) const {
  {
    std::lock_guard lock(mutex_);
    if (job_ && job_->run_id == run_id) return progress_json_locked(*job_);
  }
  const auto run = identification_run(ctx_, run_id);
  json out = run.metrics.value("progress", json::object());
  out["run_id"] = run_id;
  out["status"] = run.status;
  if (!out.contains("detail")) out["detail"] = run.status_detail;
  return out;
}

json IdentificationService::abort(std::int64_t run_id, const std::string& actor) {
  std::lock_guard lock(mutex_);
  if (!job_ || job_->run_id != run_id || job_->status != "running") {
    identification_run(ctx_, run_id);  // 404 for a run that is no identification
    throw ApiError(409, "identification run " + std::to_string(run_id) + " is not running");
  }
  job_->abort_requested = true;
  ctx_.log_event("command", actor, {{"command", "identification_abort"}}, run_id);
  return {{"run_id", run_id}, {"status", "aborting"}};
}

json IdentificationService::frf(std::int64_t run_id) const {
  {
    std::lock_guard lock(mutex_);
    if (job_ && job_->run_id == run_id && job_->status == "running") {
      const auto run = ctx_.store->get_run(run_id);
      return {{"run_id", run_id}, {"status", "running"}, {"partial", true},
              {"inputs", run.config["plan"]["inputs"]}, {"outputs", {"x_D", "y_D", "x_ND", "y_ND"}},
              {"points", job_->points}, {"frf", nullptr}, {"mode", nullptr}, {"iso14839_3", nullptr},
              {"iso14839_2", nullptr}, {"progress", progress_json_locked(*job_)}};
    }
  }
  return stored_frf_json(ctx_, run_id);
}

json stored_frf_json(const AppContext& ctx, std::int64_t run_id) {
  const auto run = identification_run(ctx, run_id);
  const auto rows = ctx.store->list_frf_points(run_id);
  const json& m = run.metrics;
  return {{"run_id", run_id},
          {"status", run.status},
          {"partial", run.status == "running"},
          {"detail", run.status_detail},
          {"inputs", run.config.contains("plan") ? run.config["plan"]["inputs"] : json::array()},
          {"outputs", {"x_D", "y_D", "x_ND", "y_ND"}},
          {"points", points_from_rows(rows)},
          {"frf", frf_json_from_rows(rows)},
          {"mode", m.value("mode", json(nullptr))},
          {"iso14839_3", m.value("iso14839_3", json(nullptr))},
          {"iso14839_2", m.value("iso14839_2", json(nullptr))},
          {"rig_time_s", m.value("rig_time_s", json(nullptr))},
          {"wall_time_s", m.value("wall_time_s", json(nullptr))},
          {"progress", m.value("progress", json(nullptr))}};
}

void IdentificationService::run_job(std::shared_ptr<Job> job) {
  auto broadcast_progress = [&] {
    json msg;
    {
      std::lock_guard lock(mutex_);
      msg = progress_json_locked(*job);
    }
    msg["op"] = "ident_progress";
    ctx_.hub->broadcast(msg);
  };
  std::vector<rt::excite::PointRecord> records;
  OrbitPeaks orbit;
  std::string final_status = "completed";
  std::string detail;
  double rig_time_s = 0.0, wall_time_s = 0.0;
  try {
    // 1. Levitation orbit before the excitation (ISO 14839-2).
    auto window = std::make_shared<OrbitWindowTap>(
        static_cast<std::size_t>(kOrbitWindowS / rig_.machine.sample_time_s), rig_.runtime->snapshot().cycles,
        static_cast<std::uint8_t>(rt::control::RigState::levitating));
    rig_.taps->add(window);
    const auto orbit_deadline = Clock::now() + std::chrono::seconds(3);
    while (!window->done() && Clock::now() < orbit_deadline && !job->abort_requested) std::this_thread::sleep_for(kPoll);
    rig_.taps->remove(window.get());
    if (window->done()) {
      const auto peaks = window->peaks_m();
      orbit = {peaks[0], peaks[1], true};
    }

    // 2. The sweep (and the optional refinement pass), on the live loop.
    auto run_pass = [&](const rt::excite::SteppedSineSchedule& schedule, const char* phase) {
      rt::ident::ExcitationSession session(schedule);
      auto last_broadcast = Clock::now() - std::chrono::seconds(1);
      const auto pass_started = Clock::now();
      {
        std::lock_guard lock(mutex_);
        job->phase = phase;
      }
      auto on_progress = [&](const rt::ident::IdentificationProgress& p, const rt::excite::SteppedSine& gen) {
        std::vector<json> fresh;
        {
          std::lock_guard lock(mutex_);
          const std::uint32_t have = static_cast<std::uint32_t>(job->points.size()) - job->record_offset;
          for (std::uint32_t i = have; i < p.records_published; ++i) {
            json point = point_json(gen.record(i), job->record_offset + i);
            job->points.push_back(point);
            fresh.push_back(std::move(point));
            job->eta.record_finished(static_cast<double>(gen.record(i).end_sample) * gen.schedule().sample_time_s);
          }
          job->eta.observe(p.elapsed_s, seconds_since(pass_started));
          const std::uint32_t next = p.records_published;
          const auto& s = gen.schedule();
          if (p.status == rt::excite::RunStatus::running && next < static_cast<std::uint32_t>(s.point_count * s.input_count))
            job->current = {{"input", api_input_name(s.inputs[next / s.point_count])},
                            {"frequency_hz", s.points[next % s.point_count].frequency_hz}};
          else
            job->current = nullptr;
        }
        for (auto& point : fresh) {
          point["op"] = "ident_point";
          point["run_id"] = job->run_id;
          ctx_.hub->broadcast(point);
        }
        if (seconds_since(last_broadcast) >= kProgressEveryS) {
          broadcast_progress();
          last_broadcast = Clock::now();
        }
        return !job->abort_requested.load();
      };
      auto outcome = rt::ident::run_identification_runtime(*rig_.runtime, session, on_progress, kPoll);
      rig_time_s += outcome.rig_time_s;
      wall_time_s += outcome.wall_time_s;
      records.insert(records.end(), outcome.records.begin(), outcome.records.end());
      {
        std::lock_guard lock(mutex_);
        job->record_offset = static_cast<std::uint32_t>(job->points.size());
        job->current = nullptr;
      }
      return outcome;
    };
    auto describe_stop = [&](const rt::ident::IdentificationOutcome& o) {
      if (!o.started) {
        final_status = "failed";
        detail = o.error;
        return false;
      }
      if (!o.stop_detail.empty()) {
        // The rig left identifying (trip, or shutdown): "failed" unless it is still levitating.
        const auto state = rig_.runtime->snapshot().state;
        final_status = state == rt::control::RigState::levitating ? "aborted" : "failed";
        detail = o.stop_detail;
        std::lock_guard lock(mutex_);
        job->abort_reason = "rig_left_identifying";
        return false;
      }
      if (o.status == rt::excite::RunStatus::aborted) {
        final_status = "aborted";
        detail = std::string("excitation aborted: ") + rt::excite::describe(o.abort_at, o.abort_reason);
        std::lock_guard lock(mutex_);
        job->abort_reason = abort_reason_name(o.abort_reason);
        return false;
      }
      return true;
    };
    const auto pass1 = run_pass(job->request.schedule, "sweep");
    if (describe_stop(pass1) && job->request.refine_mode && !job->abort_requested) {
      const auto coarse = rt::ident::estimate_first_mode(rt::ident::estimate_frf(records).radial);
      if (coarse.coarse_frequency_hz > 0.0) {
        rt::excite::SteppedSinePlan dense = job->request.plan;
        dense.extra_frequencies_hz = rt::ident::refinement_frequencies(coarse.coarse_frequency_hz, kRefineBandFraction, kRefinePoints);
        dense.points = 1;
        dense.start_hz = dense.stop_hz = dense.extra_frequencies_hz.front();
        const auto schedule = rt::excite::compile_plan(dense, rig_.machine.sample_time_s);
        {
          std::lock_guard lock(mutex_);
          job->rig_elapsed_before_s += job->eta.rig_elapsed_s();
          job->wall_elapsed_before_s += job->eta.wall_elapsed_s();
          job->eta = IdentificationEta(schedule);
          job->records_planned = job->record_offset + static_cast<std::uint32_t>(schedule.point_count * schedule.input_count);
        }
        describe_stop(run_pass(schedule, "refine"));
      } else {
        detail = "refinement skipped: no mode peak found (" + coarse.note + ")";
      }
    }

    // 3. Evaluation, stored with the run.
    {
      std::lock_guard lock(mutex_);
      job->phase = "estimating";
    }
    broadcast_progress();
    std::optional<rt::control::RadialGainSet> gains;
    std::string gains_note;
    try {
      const auto snap = rig_.runtime->snapshot();
      if (snap.gain_set_id) gains = radial_gain_set_from_record(ctx_.store->get_gain_set(snap.gain_set_id));
    } catch (const std::exception& e) {
      gains_note = e.what();
    }
    auto evaluation = evaluate_identification(records, rig_.machine, rig_.latency_cycles, gains, orbit);
    if (!evaluation.rows.empty()) ctx_.store->add_frf_points(job->run_id, evaluation.rows);
    evaluation.metrics["rig_time_s"] = rig_time_s;
    evaluation.metrics["wall_time_s"] = wall_time_s;
    if (!gains_note.empty()) evaluation.metrics["iso14839_3_note"] = gains_note;
    json progress;
    {
      std::lock_guard lock(mutex_);
      job->phase = "done";
      job->detail = detail;
      progress = progress_json_locked(*job, &final_status);  // as it reads once final
    }
    evaluation.metrics["progress"] = progress;
    ctx_.store->finish_run(job->run_id, final_status, evaluation.metrics, detail);
    {
      // Final only once stored: a client that sees it may use the stored run at once (retune).
      std::lock_guard lock(mutex_);
      job->status = final_status;
    }
    ctx_.log_event("run", job->actor, {{"action", "identification_" + final_status}, {"points", records.size()}, {"detail", detail}},
                   job->run_id);
    broadcast_progress();
    ctx_.hub->broadcast({{"op", "ident_done"}, {"run_id", job->run_id}, {"status", final_status}, {"detail", detail},
                         {"mode", evaluation.metrics["mode"]}, {"iso14839_3", evaluation.metrics["iso14839_3"]},
                         {"iso14839_2", evaluation.metrics["iso14839_2"]}});
  } catch (const std::exception& e) {
    std::cerr << "bc-server: identification run " << job->run_id << " failed: " << e.what() << "\n";
    try {
      ctx_.store->finish_run(job->run_id, "failed", {{"rig_time_s", rig_time_s}}, e.what());
    } catch (const std::exception& e2) {
      std::cerr << "bc-server: identification run " << job->run_id << " not closed: " << e2.what() << "\n";
    }
    {
      std::lock_guard lock(mutex_);
      job->status = "failed";
      job->phase = "done";
      job->detail = e.what();
    }
    broadcast_progress();
    ctx_.hub->broadcast({{"op", "ident_done"}, {"run_id", job->run_id}, {"status", "failed"}, {"detail", e.what()}});
  }
  job->thread_finished = true;
}

}  // namespace server::app
