#include "tools/commission/identification_step.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "rt/bus/sim/sim_bus.hpp"
#include "rt/excite/stepped_sine.hpp"
#include "rt/ident/flexible_model.hpp"
#include "rt/ident/frf.hpp"
#include "rt/ident/identification_run.hpp"
#include "rt/ident/mode_estimate.hpp"
#include "rt/loop/cycle_clock.hpp"
#include "rt/loop/machine_loop_config.hpp"
#include "rt/loop/rig_loop.hpp"

namespace commission {

using nlohmann::json;

namespace {

double db(std::complex<double> z) { return 20.0 * std::log10(std::abs(z)); }
double degrees(std::complex<double> z) { return std::arg(z) * 180.0 / std::numbers::pi; }

void run_cycles(rt::loop::RigLoop& loop, rt::loop::CycleClock& clock, double seconds) {
  const long n = std::lround(seconds / loop.config().sample_time_s);
  rt::telemetry::Sample s;
  rt::loop::CommandResult r;
  rt::loop::Event e;
  for (long k = 0; k < n; ++k) {
    loop.cycle(clock.wait_next());
    while (loop.telemetry().try_pop(s)) {
    }
    while (loop.results().try_pop(r)) {
    }
    while (loop.events().try_pop(e)) {
    }
  }
}

}  // namespace

json run_identification(const rt::model::MachineParameters& machine, const rt::twin::RigSimParameters& rig,
                        const ControllerUnderTest& controller, const IdentificationOptions& options) {
  rt::excite::SteppedSinePlan plan;
  plan.start_hz = options.f_min_hz;
  plan.stop_hz = options.f_max_hz;
  plan.points = options.points;
  const rt::excite::SteppedSineSchedule schedule = rt::excite::compile_plan(plan, machine.sample_time_s);

  rt::loop::LoopConfig config = rt::loop::loop_config_for(machine);
  config.telemetry_capacity = 256;  // drained every cycle
  rt::bus::sim::SimBus bus(rig);
  rt::loop::RigLoop loop(config, bus);
  const rt::control::GainCheck check = loop.load_initial_gains(controller.radial, controller.axial, 1);
  if (!check.ok) throw std::invalid_argument(std::string("gain set rejected: ") + check.reason);
  rt::loop::VirtualClock clock(config.sample_time_s);
  clock.start();
  run_cycles(loop, clock, 0.01);
  rt::loop::Command lift;
  lift.type = rt::loop::CommandType::lift;
  loop.commands().try_push(lift);
  for (double t = 0.0; t < 1.0 && loop.state() != rt::control::RigState::levitating; t += 0.005)
    run_cycles(loop, clock, 0.005);
  json out;
  if (loop.state() != rt::control::RigState::levitating) {
    out["status"] = "failed";
    out["detail"] = "did not reach levitating within 1 s";
    return out;
  }
  run_cycles(loop, clock, options.hold_s);

  auto sweep = [&](const rt::excite::SteppedSineSchedule& s) {
    rt::ident::ExcitationSession session(s);
    return rt::ident::run_identification_virtual(loop, clock, session);
  };
  rt::ident::IdentificationOutcome outcome = sweep(schedule);
  std::vector<rt::excite::PointRecord> records = outcome.records;
  double rig_time_s = outcome.rig_time_s;
  rt::ident::FrfEstimate frf = rt::ident::estimate_frf(records);
  const bool finished = outcome.status == rt::excite::RunStatus::finished;
  if (finished && options.refine_mode) {
    const rt::ident::ModeEstimate coarse = rt::ident::estimate_first_mode(frf.radial);
    if (coarse.coarse_frequency_hz > 0.0) {
      rt::excite::SteppedSinePlan dense = plan;
      // The dense band spans the coarse peak's two grid neighbours: a ±8 % band around the coarse peak
      // alone misses a mode that lies between two grid points (587 Hz between 514 and 620 Hz here).
      double below = coarse.coarse_frequency_hz, above = coarse.coarse_frequency_hz;
      for (const auto& p : frf.radial) {
        if (p.frequency_hz < coarse.coarse_frequency_hz && (below == coarse.coarse_frequency_hz || p.frequency_hz > below))
          below = p.frequency_hz;
        if (p.frequency_hz > coarse.coarse_frequency_hz && (above == coarse.coarse_frequency_hz || p.frequency_hz < above))
          above = p.frequency_hz;
      }
      const double centre = 0.5 * (below + above);
      dense.extra_frequencies_hz = rt::ident::refinement_frequencies(centre, (above - below) / (above + below), 31);
      dense.points = 1;  // the grid is the dense band alone
      dense.start_hz = dense.stop_hz = dense.extra_frequencies_hz.front();
      outcome = sweep(rt::excite::compile_plan(dense, machine.sample_time_s));
      records.insert(records.end(), outcome.records.begin(), outcome.records.end());
      rig_time_s += outcome.rig_time_s;
      frf = rt::ident::estimate_frf(records);
    }
  }
  out["status"] = rt::excite::to_string(outcome.status);
  out["abort_reason"] = rt::excite::to_string(outcome.abort_reason);
  out["detail"] = outcome.error.empty() ? outcome.stop_detail : outcome.error;
  out["rig_time_s"] = rig_time_s;
  std::vector<double> frequencies;
  for (const auto& p : frf.radial) frequencies.push_back(p.frequency_hz);
  const auto rigid = rt::ident::design_model_frf(machine, bus.latency_cycles(), frequencies);
  const rt::ident::ModeEstimate mode = rt::ident::estimate_first_mode(frf.radial);

  static const char* kChannel[4] = {"x_D", "y_D", "x_ND", "y_ND"};
  json points = json::array();
  double rigid_band_max_db = 0.0, low_max_std = 0.0, peak_over_rigid_db = -INFINITY;
  for (std::size_t k = 0; k < frf.radial.size(); ++k) {
    const auto& p = frf.radial[k];
    json diagonal = json::object();
    double min_coherence = 1.0, max_std = 0.0;
    for (int i = 0; i < 4; ++i) {
      const std::complex<double> g = p.plant(i, i), m = rigid[k](i, i);
      diagonal[kChannel[i]] = {{"identified_db", db(g)}, {"identified_deg", degrees(g)},
                               {"rigid_model_db", db(m)}, {"rigid_model_deg", degrees(m)}};
      min_coherence = std::min(min_coherence, p.coherence(i, i));
      max_std = std::max(max_std, p.relative_std(i, i));
      const double difference = std::abs(db(g) - db(m));
      // the rigid band: above the uncertain low end, below the flexible mode's skirt
      if (p.frequency_hz >= 10.0 && (!mode.found || p.frequency_hz <= 0.5 * mode.frequency_hz))
        rigid_band_max_db = std::max(rigid_band_max_db, difference);
      if (mode.found && std::abs(p.frequency_hz - mode.frequency_hz) <= 0.08 * mode.frequency_hz)
        peak_over_rigid_db = std::max(peak_over_rigid_db, db(g) - db(m));
    }
    if (p.frequency_hz < 10.0) low_max_std = std::max(low_max_std, max_std);
    points.push_back({{"frequency_hz", p.frequency_hz}, {"diagonal", diagonal},
                      {"min_coherence", min_coherence}, {"max_relative_std", max_std}});
  }
  out["points"] = points;
  out["summary"] = {{"radial_points", frf.radial.size()},
                    {"mode_found", mode.found},
                    {"mode_frequency_hz", mode.frequency_hz},
                    {"mode_damping_ratio", mode.damping_ratio},
                    {"mode_note", mode.note},
                    {"mode_peak_over_rigid_db", mode.found ? json(peak_over_rigid_db) : json(nullptr)},
                    {"rigid_band_max_deviation_db", rigid_band_max_db},
                    {"below_10_hz_max_relative_std", low_max_std}};
  return out;
}

}  // namespace commission
