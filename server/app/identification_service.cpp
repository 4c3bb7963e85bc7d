#include "server/app/identification_service.hpp"

#include <stdexcept>

#include "db/store.hpp"
#include "rt/loop/rig_runtime.hpp"
#include "server/app/app_context.hpp"
#include "server/app/errors.hpp"
#include "server/app/model_service.hpp"

namespace server::app {

db::RunRecord identification_run_record(const AppContext& ctx, std::int64_t run_id) {
  auto run = ctx.store->get_run(run_id);  // db::NotFound
  if (run.kind != "identification")
    throw NotFound("run " + std::to_string(run_id) + " is a " + run.kind + " run, not an identification");
  return run;
}

IdentificationService::IdentificationService(AppContext& ctx, IdentificationRig rig) : ctx_(ctx), rig_(std::move(rig)) {
  if (!ctx_.identification_announcer) throw std::logic_error("identification service without an announcer");
}

IdentificationService::~IdentificationService() { stop(); }

bool IdentificationService::running() const {
  std::lock_guard lock(mutex_);
  return job_ && job_->running();
}

void IdentificationService::stop() {
  std::thread t;
  {
    std::lock_guard lock(mutex_);
    stopped_ = true;
    if (job_) job_->request_abort();
    t = std::move(thread_);
  }
  if (t.joinable()) t.join();
}

std::shared_ptr<const IdentificationJob> IdentificationService::job_of(std::int64_t run_id) const {
  std::lock_guard lock(mutex_);
  if (job_ && job_->run_id() == run_id) return job_;
  return nullptr;
}

IdentificationStart IdentificationService::start(IdentificationRequest request, const std::string& actor) {
  const auto refuse_if_busy = [&] {
    if (stopped_) throw Unavailable("the rig is shutting down");
    if (job_ && job_->running())
      throw Busy("identification run " + std::to_string(job_->run_id()) + " is still running (one at a time)");
  };
  std::thread finishing;
  {
    std::lock_guard lock(mutex_);
    refuse_if_busy();
    if (job_ && !job_->thread_finished()) finishing = std::move(thread_);
  }
  // The previous run's status is final (a client polling it may start the next one at once); its
  // thread is only storing and announcing the result, which takes milliseconds. Joined unlocked.
  if (finishing.joinable()) finishing.join();
  std::lock_guard lock(mutex_);
  refuse_if_busy();  // a concurrent start may have won meanwhile
  const auto snap = rig_.runtime->snapshot();
  if (snap.state != rt::control::RigState::levitating)
    throw WrongState(std::string("identification needs a levitating rotor (rig is ") + rt::control::to_string(snap.state) + ")");
  if (thread_.joinable()) thread_.join();  // the previous job's thread has returned: joins at once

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
  start.config = {{"plan", plan_json(request)},
                  {"actor", actor},
                  {"rig", ctx_.config.rig},
                  {"rig_clock", ctx_.config.rig_clock},
                  {"latency_cycles", rig_.latency_cycles}};
  start.software_version = kSoftwareVersion;
  const auto run = ctx_.store->begin_run(start);

  IdentificationStart out;
  const IdentificationPass first = sweep_pass(request);
  out.method = request.method;
  out.inputs = first.inputs();
  out.frequencies_hz = first.frequencies_hz();
  out.parent_run_id = start.parent_run_id;
  out.nominal_s = eta_of(first).nominal_total_s();

  auto job = std::make_shared<IdentificationJob>(ctx_, rig_, *ctx_.identification_announcer, run.id, std::move(request), actor);
  job_ = job;
  ctx_.log_event("run", actor, {{"action", "identification_started"}, {"records_planned", job->progress().records_planned}},
                 run.id);
  thread_ = std::thread([job] { job->run(); });
  out.progress = job->progress();
  return out;
}

void IdentificationService::abort(std::int64_t run_id, const std::string& actor) {
  std::lock_guard lock(mutex_);
  if (!job_ || job_->run_id() != run_id || !job_->running()) {
    identification_run_record(ctx_, run_id);  // NotFound for a run that is no identification
    throw WrongState("identification run " + std::to_string(run_id) + " is not running");
  }
  job_->request_abort();
  ctx_.log_event("command", actor, {{"command", "identification_abort"}}, run_id);
}

}  // namespace server::app
