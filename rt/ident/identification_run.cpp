#include "rt/ident/identification_run.hpp"

#include <algorithm>
#include <thread>


namespace rt::ident {

using excite::RunStatus;

namespace {

IdentificationProgress progress_of(const IdentificationSession& g) {
  IdentificationProgress p;
  p.records_published = g.records_published();
  p.records_planned = g.records_planned();
  p.elapsed_s = static_cast<double>(g.samples_elapsed()) * g.sample_time_s();
  p.planned_s = g.nominal_duration_s();
  p.status = g.status();
  p.fraction = p.status == RunStatus::completed ? 1.0 : std::min(1.0, p.planned_s > 0 ? p.elapsed_s / p.planned_s : 0.0);
  return p;
}

bool running(RunStatus s) { return s == RunStatus::idle || s == RunStatus::running; }

constexpr std::chrono::milliseconds kPromptPoll{1};

void finish(IdentificationOutcome& out, IdentificationSession& session) {
  session.service();  // the last block's analysis
  out.status = session.status();
  out.abort_reason = session.abort_reason();
  out.abort_at = session.abort_snapshot();
  out.records = collect_records(session);
  out.distortion = session.distortion();
  out.peak_current_a = session.peak_current_a();
  out.peak_displacement_m = session.peak_displacement_m();
}

}  // namespace

std::vector<excite::PointRecord> collect_records(const IdentificationSession& session) {
  const std::uint32_t n = session.records_published();
  std::vector<excite::PointRecord> out;
  out.reserve(n);
  for (std::uint32_t i = 0; i < n; ++i) out.push_back(session.record(i));
  return out;
}

IdentificationOutcome run_identification_virtual(rt::loop::RigLoop& loop, rt::loop::CycleClock& clock,
                                                 IdentificationSession& session, const SessionProgressCallback& progress,
                                                 double progress_every_s) {
  IdentificationOutcome out;
  const auto wall0 = std::chrono::steady_clock::now();
  if (loop.state() != rt::control::RigState::levitating) {
    out.error = std::string("rig must be levitating, is ") + rt::control::to_string(loop.state());
    return out;
  }
  if (session.records_planned() == 0) {
    out.error = "empty schedule";
    return out;
  }
  IdentificationSession& gen = session;
  loop.set_excitation(&session);
  gen.start();
  rt::loop::Command begin;
  begin.type = rt::loop::CommandType::identify_begin;
  loop.commands().try_push(begin);
  rt::loop::CommandResult result;
  rt::telemetry::Sample sample;
  const double ts = loop.config().sample_time_s;
  const auto every = static_cast<std::uint64_t>(std::max(1.0, progress_every_s / ts));
  std::uint64_t cycles = 0;
  bool seen_identifying = false;
  while (true) {
    loop.cycle(clock.wait_next());
    ++cycles;
    while (loop.telemetry().try_pop(sample)) {
    }
    while (loop.results().try_pop(result)) {
      if (!result.accepted && !seen_identifying) {
        out.error = std::string("identify_begin refused: ") + (result.reason ? result.reason : "?");
      }
    }
    rt::loop::Event ev;
    while (loop.events().try_pop(ev)) {
    }
    if (!out.error.empty()) break;
    const rt::control::RigState st = loop.state();
    if (st == rt::control::RigState::identifying) seen_identifying = true;
    if (seen_identifying && st != rt::control::RigState::identifying) {
      out.stop_detail = std::string("rig left identifying: ") + rt::control::to_string(st);
      break;
    }
    gen.service();
    if (!running(gen.status())) break;
    if (progress && cycles % every == 0 && !progress(progress_of(gen), gen)) gen.request_abort();
  }
  if (loop.state() == rt::control::RigState::identifying) {
    rt::loop::Command end;
    end.type = rt::loop::CommandType::identify_end;
    loop.commands().try_push(end);
    for (int k = 0; k < 4; ++k) {
      loop.cycle(clock.wait_next());
      ++cycles;
      while (loop.results().try_pop(result)) {
      }
    }
  }
  loop.set_excitation(nullptr);
  out.started = seen_identifying;
  finish(out, gen);
  out.rig_time_s = static_cast<double>(cycles) * ts;
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (progress) progress(progress_of(gen), gen);
  return out;
}

IdentificationOutcome run_identification_runtime(rt::loop::RigRuntime& runtime, IdentificationSession& session,
                                                 const SessionProgressCallback& progress,
                                                 std::chrono::milliseconds poll_interval) {
  IdentificationOutcome out;
  const auto wall0 = std::chrono::steady_clock::now();
  IdentificationSession& gen = session;
  const double t0 = runtime.snapshot().time_s;
  runtime.set_excitation(&session);
  gen.start();
  rt::loop::Command begin;
  begin.type = rt::loop::CommandType::identify_begin;
  const rt::loop::SendResult r = runtime.send(begin);
  if (!r.accepted) {
    runtime.set_excitation(nullptr);
    out.error = "identify_begin refused: " + r.reason;
    return out;
  }
  out.started = true;
  while (running(gen.status())) {
    // While the multisine waits for its shaped tables, every poll interval would be excitation time
    // spent waiting (on a twin in fast virtual time, seconds of rig time per interval).
    std::this_thread::sleep_for(gen.awaiting_service() ? std::min(poll_interval, kPromptPoll) : poll_interval);
    gen.service();
    const auto snap = runtime.snapshot();
    if (snap.state != rt::control::RigState::identifying) {
      out.stop_detail = std::string("rig left identifying: ") + rt::control::to_string(snap.state);
      break;
    }
    if (progress && !progress(progress_of(gen), gen)) gen.request_abort();
  }
  rt::loop::Command end;
  end.type = rt::loop::CommandType::identify_end;
  if (runtime.snapshot().state == rt::control::RigState::identifying) runtime.send(end);
  runtime.set_excitation(nullptr);
  finish(out, gen);
  out.rig_time_s = runtime.snapshot().time_s - t0;
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (progress) progress(progress_of(gen), gen);
  return out;
}

IdentificationOutcome run_identification_runtime(rt::loop::RigRuntime& runtime, SteppedSineSession& session,
                                                 const ProgressCallback& progress,
                                                 std::chrono::milliseconds poll_interval) {
  SessionProgressCallback wrapped;
  if (progress)
    wrapped = [&](const IdentificationProgress& p, const IdentificationSession&) { return progress(p, session.generator()); };
  return run_identification_runtime(runtime, static_cast<IdentificationSession&>(session), wrapped, poll_interval);
}

}  // namespace rt::ident
