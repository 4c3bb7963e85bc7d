#include "rt/loop/liftup.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

namespace rt::loop {

namespace {
std::string fmt_fail(const char* end, const char* what, double value, const char* op, double limit) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s %s %.4g %s %.4g", end, what, value, op, limit);
  return buf;
}
}  // namespace

void compute_liftup_metrics(const LiftupTraces& tr, const LiftupOptions& options, const LiftupRequirements& req,
                            LiftupResult& result) {
  const std::size_t n = tr.time_s.size();
  result.failures.clear();
  if (n == 0) {
    result.pass = false;
    result.failures.push_back("no samples");
    return;
  }
  const double t_end = tr.time_s.back();
  const double t_steady = t_end - options.steady_window_s;
  static const char* kEnd[2] = {"D", "ND"};
  for (int e = 0; e < 2; ++e) {
    EndMetrics m;
    double max_y = -1e9, sum_i2 = 0.0, sum_err = 0.0;
    std::size_t n_steady = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const double x = tr.position_m[2 * e][k], y = tr.position_m[2 * e + 1][k];
      max_y = std::max(max_y, y);
      const double i = std::hypot(tr.current_dq_a[e][0][k], tr.current_dq_a[e][1][k]);
      m.peak_current_a = std::max(m.peak_current_a, i);
      if (std::hypot(x, y) > req.settle_band_m) m.settling_time_s = tr.time_s[k];
      if (tr.time_s[k] >= t_steady) {
        sum_i2 += i * i;
        sum_err += std::hypot(x, y);
        ++n_steady;
      }
    }
    m.overshoot_m = std::max(0.0, max_y);
    if (n_steady > 0) {
      m.steady_rms_current_a = std::sqrt(sum_i2 / static_cast<double>(n_steady));
      m.final_error_m = sum_err / static_cast<double>(n_steady);
    }
    result.ends[e] = m;
    if (m.overshoot_m > req.max_overshoot_m)
      result.failures.push_back(fmt_fail(kEnd[e], "overshoot_m", m.overshoot_m, ">", req.max_overshoot_m));
    if (m.settling_time_s > req.max_settling_time_s)
      result.failures.push_back(fmt_fail(kEnd[e], "settling_time_s", m.settling_time_s, ">", req.max_settling_time_s));
    // measured currents carry noise and quantisation: a current limited at the drive limit passes
    if (m.peak_current_a > req.max_peak_current_a * 1.01)
      result.failures.push_back(fmt_fail(kEnd[e], "peak_current_a", m.peak_current_a, ">", req.max_peak_current_a));
    if (m.steady_rms_current_a > req.max_steady_rms_current_a)
      result.failures.push_back(fmt_fail(kEnd[e], "steady_rms_current_a", m.steady_rms_current_a, ">",
                                         req.max_steady_rms_current_a));
    if (m.final_error_m > req.max_final_error_m)
      result.failures.push_back(fmt_fail(kEnd[e], "final_error_m", m.final_error_m, ">", req.max_final_error_m));
  }
  if (!result.reached_levitation) result.failures.push_back("did not reach levitating");
  if (result.trip_cause != control::TripCause::none)
    result.failures.push_back(std::string("tripped: ") + control::to_string(result.trip_cause));
  result.pass = result.failures.empty();
}

LiftupResult run_liftup(bus::Bus& bus, const LoopConfig& config, const control::RadialGainSet& radial,
                        const control::AxialPidGains& axial, const LiftupOptions& options,
                        const LiftupRequirements& requirements) {
  LiftupResult result;
  LoopConfig cfg = config;
  cfg.telemetry_capacity = 1024;  // drained every cycle below
  RigLoop loop(cfg, bus);
  const control::GainCheck check = loop.load_initial_gains(radial, axial, 0);
  if (!check.ok) {
    result.failures.push_back(std::string("gain set rejected: ") + check.reason);
    return result;
  }
  VirtualClock clock(cfg.sample_time_s);
  clock.start();
  const auto wall0 = std::chrono::steady_clock::now();
  const auto n_before = static_cast<std::uint64_t>(std::llround(options.settle_before_s / cfg.sample_time_s));
  const auto n_run = static_cast<std::uint64_t>(std::llround(options.duration_s / cfg.sample_time_s));
  telemetry::Sample s;
  for (std::uint64_t k = 0; k < n_before; ++k) {
    loop.cycle(clock.wait_next());
    while (loop.telemetry().try_pop(s)) {
    }
  }
  Command lift;
  lift.type = CommandType::lift;
  lift.profile = options.profile;
  lift.ramp_time_s = options.ramp_time_s;
  loop.commands().try_push(lift);
  const double t0 = static_cast<double>(n_before) * cfg.sample_time_s;
  const int dec = std::max(1, options.trace_decimation);
  LiftupTraces& tr = result.traces;
  const std::size_t reserve = static_cast<std::size_t>(n_run / static_cast<std::uint64_t>(dec) + 2);
  tr.time_s.reserve(reserve);
  for (auto& p : tr.position_m) p.reserve(reserve);
  std::uint64_t idx = 0;
  for (std::uint64_t k = 0; k < n_run; ++k) {
    if (options.stop_requested && k % LiftupOptions::kStopCheckCycles == 0 && options.stop_requested()) {
      result.stopped = true;
      result.failures.push_back("stopped before the end of the simulation");
      return result;
    }
    loop.cycle(clock.wait_next());
    if (loop.state() == control::RigState::levitating) result.reached_levitation = true;
    while (loop.telemetry().try_pop(s)) {
      if (s.time_s < t0 || (idx++ % static_cast<std::uint64_t>(dec)) != 0) continue;
      tr.time_s.push_back(s.time_s - t0);
      for (int i = 0; i < 4; ++i) tr.position_m[i].push_back(s.position_m[i]);
      for (int e = 0; e < 2; ++e)
        for (int a = 0; a < 2; ++a) {
          tr.current_dq_a[e][a].push_back(s.current_meas_dq_a[e][a]);
          tr.current_ref_dq_a[e][a].push_back(s.current_ref_dq_a[e][a]);
        }
      tr.state.push_back(s.state);
    }
  }
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  result.simulated_time_s = static_cast<double>(n_before + n_run) * cfg.sample_time_s;
  const RuntimeSnapshot snap = loop.snapshot();
  result.final_state = snap.state;
  if (snap.trips > 0) result.trip_cause = snap.last_trip_cause;
  compute_liftup_metrics(tr, options, requirements, result);
  return result;
}

namespace {
void append(LiftupTraces& tr, const telemetry::Sample& s, double t0) {
  tr.time_s.push_back(s.time_s - t0);
  for (int i = 0; i < 4; ++i) tr.position_m[i].push_back(s.position_m[i]);
  for (int e = 0; e < 2; ++e)
    for (int a = 0; a < 2; ++a) {
      tr.current_dq_a[e][a].push_back(s.current_meas_dq_a[e][a]);
      tr.current_ref_dq_a[e][a].push_back(s.current_ref_dq_a[e][a]);
    }
  tr.state.push_back(s.state);
}
}  // namespace

LiftupResult run_liftup_on_runtime(RigRuntime& runtime, const LiftupOptions& options,
                                   const LiftupRequirements& requirements) {
  LiftupResult result;
  telemetry::Sample s;
  while (runtime.telemetry().try_pop(s)) {
  }
  const RuntimeSnapshot before = runtime.snapshot();
  Command lift;
  lift.type = CommandType::lift;
  lift.profile = options.profile;
  lift.ramp_time_s = options.ramp_time_s;
  const auto wall0 = std::chrono::steady_clock::now();
  const SendResult sent = runtime.send(lift);
  if (!sent.accepted) {
    result.failures.push_back("lift refused: " + sent.reason);
    return result;
  }
  const double period = runtime.config().sample_time_s;
  const double t0 = static_cast<double>(sent.cycle) * period;
  const int dec = std::max(1, options.trace_decimation);
  std::uint64_t idx = 0;
  const auto wall_limit = wall0 + std::chrono::duration<double>(10.0 * options.duration_s + 5.0);
  double last_t = 0.0;
  while (last_t < options.duration_s && std::chrono::steady_clock::now() < wall_limit) {
    bool any = false;
    while (runtime.telemetry().try_pop(s)) {
      any = true;
      if (s.cycle < sent.cycle) continue;
      last_t = s.time_s - t0;
      if (s.state == static_cast<std::uint8_t>(control::RigState::levitating)) result.reached_levitation = true;
      if ((idx++ % static_cast<std::uint64_t>(dec)) == 0) append(result.traces, s, t0);
    }
    if (!any) std::this_thread::sleep_for(std::chrono::microseconds(500));
    if (!runtime.running()) break;
  }
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  result.simulated_time_s = last_t;
  const RuntimeSnapshot snap = runtime.snapshot();
  result.final_state = snap.state;
  if (snap.trips > before.trips) result.trip_cause = snap.last_trip_cause;
  if (snap.dropped_telemetry > before.dropped_telemetry)
    result.failures.push_back("telemetry dropped during the run: metrics incomplete");
  std::vector<std::string> extra = result.failures;
  compute_liftup_metrics(result.traces, options, requirements, result);
  result.failures.insert(result.failures.end(), extra.begin(), extra.end());
  result.pass = result.failures.empty();
  return result;
}

}  // namespace rt::loop
