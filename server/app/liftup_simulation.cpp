#include "server/app/liftup_simulation.hpp"

#include <algorithm>
#include <cmath>

#include "config/loader/machine_config.hpp"
#include "db/errors.hpp"
#include "db/store.hpp"
#include "rt/bus/design_model/design_model_bus.hpp"
#include "server/app/errors.hpp"
#include "server/app/gainset_service.hpp"
#include "server/app/liftup_requirements.hpp"
#include "server/app/loop_config.hpp"
#include "server/app/model_service.hpp"
#include "server/jobs/job_pool.hpp"

namespace server::app {

using nlohmann::json;

namespace {

json end_metrics_json(const rt::loop::EndMetrics& e) {
  return {{"overshoot_m", e.overshoot_m},
          {"settling_time_s", e.settling_time_s},
          {"peak_current_a", e.peak_current_a},
          {"steady_rms_current_a", e.steady_rms_current_a},
          {"final_error_m", e.final_error_m}};
}

}  // namespace

const std::array<const char*, 12>& liftup_simulation_channels() {
  static const std::array<const char*, 12> names = {"x_d_m",        "y_d_m",        "x_nd_m",        "y_nd_m",
                                                    "i_meas_d_d_a", "i_meas_q_d_a", "i_meas_d_nd_a", "i_meas_q_nd_a",
                                                    "i_ref_d_d_a",  "i_ref_q_d_a",  "i_ref_d_nd_a",  "i_ref_q_nd_a"};
  return names;
}

double liftup_trace_value(const rt::loop::LiftupTraces& t, std::size_t channel, std::size_t k) {
  if (channel < 4) return t.position_m[channel][k];
  if (channel < 8) return t.current_dq_a[(channel - 4) / 2][(channel - 4) % 2][k];
  return t.current_ref_dq_a[(channel - 8) / 2][(channel - 8) % 2][k];
}

LiftupSimulation simulate_liftup(AppContext& ctx, const LiftupSimulationRequest& request, const std::string& actor) {
  db::GainSetRecord gs;
  if (request.gain_set_id) {
    try {
      gs = ctx.store->get_gain_set(*request.gain_set_id);
    } catch (const db::NotFound& e) {
      throw NotFound(e.what(), "gainset_id");
    }
  } else {
    auto active = ctx.store->active_gain_set();
    if (!active) throw FieldError("gainset_id", "", "is required (no gain set is active)", FieldError::Kind::malformed);
    gs = *active;
  }
  rt::loop::LiftupOptions options = request.options;
  // Cancellation (DELETE /api/jobs/{id}) and the job time limit stop the simulation between cycles;
  // check_stop then answers why, before anything is stored.
  options.stop_requested = [] { return jobs::JobPool::stop_requested(); };
  // Step IV simulates the design model the gain set was designed on (the run records it).
  CurrentModel model{ctx.store->get_model(gs.model_id), {}};
  model.parameters = cfg::parse_machine_parameters(model.record.parameters);
  const auto radial = radial_gain_set_from_record(gs);
  const auto axial = axial_gains_from_record(gs);
  rt::bus::DesignModelBusConfig bus_config;
  bus_config.machine = model.parameters;
  rt::bus::DesignModelBus bus(bus_config);
  const auto requirements = liftup_requirements_for(model.parameters, model.record.id);
  if (ctx.jobs) ctx.jobs->report_progress(0.1);
  auto result =
      rt::loop::run_liftup(bus, loop_config_for(model.parameters), radial, axial, options, requirements.limits);
  jobs::JobPool::check_stop();
  if (ctx.jobs) ctx.jobs->report_progress(0.7);

  json metrics = {{"ends", json::array({end_metrics_json(result.ends[0]), end_metrics_json(result.ends[1])})},
                  {"pass", result.pass},
                  {"failures", result.failures},
                  {"requirements", requirements_json(requirements, result)},
                  {"reached_levitation", result.reached_levitation},
                  {"final_state", rt::control::to_string(result.final_state)},
                  {"trip_cause", rt::control::to_string(result.trip_cause)},
                  {"simulated_time_s", result.simulated_time_s},
                  {"wall_time_s", result.wall_time_s}};
  db::RunStart start;
  start.kind = "liftup_sim";
  start.gain_set_id = gs.id;
  start.model_id = model.record.id;
  start.config = {{"bus", "design_model"}, {"profile", request.profile}, {"ramp_s", options.ramp_time_s},
                  {"duration_s", options.duration_s}, {"actor", actor}};
  start.software_version = kSoftwareVersion;
  for (const char* name : liftup_simulation_channels()) start.channels.push_back({name, name[0] == 'i' ? "A" : "m"});
  start.sample_rate_hz = 1.0 / model.parameters.sample_time_s;
  auto run = ctx.store->begin_run(start);
  const auto& t = result.traces;
  const std::size_t total = t.time_s.size();
  const std::size_t channels = liftup_simulation_channels().size();
  for (std::size_t first = 0; first < total; first += 2000) {
    const std::size_t count = std::min<std::size_t>(2000, total - first);
    db::ChunkInput chunk;
    chunk.first_sample = static_cast<std::int64_t>(first);
    chunk.t0_ns = run.started_ns + static_cast<std::int64_t>(std::llround(t.time_s[first] * 1e9));
    chunk.count = static_cast<std::int64_t>(count);
    chunk.data.resize(channels * count);
    for (std::size_t c = 0; c < channels; ++c)
      for (std::size_t k = 0; k < count; ++k)
        chunk.data[c * count + k] = static_cast<float>(liftup_trace_value(t, c, first + k));
    ctx.store->append_chunk(run.id, std::move(chunk));
  }
  run = ctx.store->finish_run(run.id, "completed", metrics);
  ctx.log_event("run", actor, {{"action", "liftup_simulated"}, {"gain_set_id", gs.id}, {"pass", result.pass}}, run.id);

  LiftupSimulation out;
  out.run_id = run.id;
  out.gain_set_id = gs.id;
  out.model_id = model.record.id;
  out.result = std::move(result);
  out.metrics = std::move(metrics);
  return out;
}

}  // namespace server::app
