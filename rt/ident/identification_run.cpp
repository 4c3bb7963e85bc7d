#include "rt/ident/identification_run.hpp"

#include <thread>

#include "rt/ident/frf.hpp"

namespace rt::ident {

using excite::RunStatus;

ExcitationSession::ExcitationSession(const excite::SteppedSineSchedule& schedule)
    : generator_(std::make_unique<excite::SteppedSine>()) {
  generator_->load(schedule);
}

void ExcitationSession::add(const rt::loop::ExcitationContext& ctx, rt::control::RadialVector& radial_a,
                            double& axial_a) noexcept {
  excite::CycleSignals s;
  for (int i = 0; i < 4; ++i) {
    s.position_m[i] = ctx.position_m(i);
    s.current_a[i] = radial_a(i);
  }
  s.position_m[4] = ctx.axial_position_m;
  s.current_a[4] = axial_a;
  generator_->step(s);
  for (int i = 0; i < 4; ++i) radial_a(i) = s.current_a[i];
  axial_a = s.current_a[4];
}

namespace {

IdentificationProgress progress_of(const excite::SteppedSine& g) {
  IdentificationProgress p;
  const auto& s = g.schedule();
  p.records_published = g.records_published();
  p.records_planned = static_cast<std::uint32_t>(s.point_count * s.input_count);
  p.elapsed_s = static_cast<double>(g.samples_elapsed()) * s.sample_time_s;
  p.planned_s = s.nominal_duration_s();
  p.status = g.status();
  p.fraction = p.status == RunStatus::completed ? 1.0 : std::min(1.0, p.planned_s > 0 ? p.elapsed_s / p.planned_s : 0.0);
  return p;
}

bool running(RunStatus s) { return s == RunStatus::idle || s == RunStatus::running; }

}  // namespace

IdentificationOutcome run_identification_virtual(rt::loop::RigLoop& loop, rt::loop::CycleClock& clock,
                                                 ExcitationSession& session, const ProgressCallback& progress,
                                                 double progress_every_s) {
  IdentificationOutcome out;
  const auto wall0 = std::chrono::steady_clock::now();
  if (loop.state() != rt::control::RigState::levitating) {
    out.error = std::string("rig must be levitating, is ") + rt::control::to_string(loop.state());
    return out;
  }
  excite::SteppedSine& gen = session.generator();
  if (gen.schedule().point_count == 0) {
    out.error = "empty schedule";
    return out;
  }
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
  out.status = gen.status();
  out.abort_reason = gen.abort_reason();
  out.abort_at = gen.abort_snapshot();
  out.records = collect_records(gen);
  out.rig_time_s = static_cast<double>(cycles) * ts;
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (progress) progress(progress_of(gen), gen);
  return out;
}

IdentificationOutcome run_identification_runtime(rt::loop::RigRuntime& runtime, ExcitationSession& session,
                                                 const ProgressCallback& progress,
                                                 std::chrono::milliseconds poll_interval) {
  IdentificationOutcome out;
  const auto wall0 = std::chrono::steady_clock::now();
  excite::SteppedSine& gen = session.generator();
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
    std::this_thread::sleep_for(poll_interval);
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
  out.status = gen.status();
  out.abort_reason = gen.abort_reason();
  out.abort_at = gen.abort_snapshot();
  out.records = collect_records(gen);
  out.rig_time_s = runtime.snapshot().time_s - t0;
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (progress) progress(progress_of(gen), gen);
  return out;
}

}  // namespace rt::ident
