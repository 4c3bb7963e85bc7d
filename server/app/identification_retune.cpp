#include "server/app/identification_retune.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "config/loader/machine_config.hpp"
#include "db/errors.hpp"
#include "db/store.hpp"
#include "rt/design/design_error.hpp"
#include "rt/ident/flexible_model.hpp"
#include "rt/ident/parameter_fit.hpp"
#include "rt/ident/retune.hpp"
#include "server/app/gainset_service.hpp"
#include "server/app/json_matrix.hpp"
#include "server/app/app_context.hpp"
#include "server/app/errors.hpp"
#include "server/app/identification_results.hpp"
#include "server/jobs/job_pool.hpp"

namespace server::app {

using nlohmann::json;

namespace {

constexpr const char* kIdentifiedLineage = "rig_identified";
constexpr std::size_t kMinFitFrequencies = 6;

json flexible_json(const rt::ident::FlexibleModelParameters& p) {
  return {{"position_stiffness_n_per_m", p.position_stiffness_n_per_m},
          {"current_stiffness_n_per_a", p.current_stiffness_n_per_a},
          {"bending_frequency_hz", p.bending_frequency_hz},
          {"bending_damping_ratio", p.bending_damping_ratio},
          {"shape_bearing", p.shape_bearing},
          {"shape_sensor", p.shape_sensor},
          {"actuator_bandwidth_rad_s", p.actuator_bandwidth_rad_s},
          {"actuator_delay_s", p.actuator_delay_s},
          {"latency_cycles", p.latency_cycles}};
}

/// Peak |S_jj| per axis and the ISO 14839-3 zone of the worst.
json peaks_json(const std::vector<rt::ident::Matrix4cd>& s, const std::vector<double>& f) {
  const SensitivityPeaks p = sensitivity_peaks(s, f);
  const auto limits = rt::ident::iso14839_3_sensitivity_limits();
  return {{"sensitivity_peak", p.peak}, {"sensitivity_peak_hz", p.peak_hz}, {"worst_peak", p.worst},
          {"zone", std::string(1, rt::ident::to_char(rt::ident::classify(p.worst, limits)))}};
}

/// The parent's machine parameters with the fitted values written in (and their provenance).
json identified_parameters(const json& parent, const rt::ident::FlexibleModelParameters& m, std::int64_t run_id) {
  json out = parent;
  const std::string note = "identified from the FRF of run " + std::to_string(run_id) + " (mean of D and ND";
  auto set = [&](const char* key, double value, const std::string& detail) {
    if (out.contains(key) && out[key].is_object()) {
      out[key]["value"] = value;
      out[key]["source"] = "identified";
      out[key]["note"] = note + detail;
    } else {
      out[key] = value;
    }
  };
  const auto& kx = m.position_stiffness_n_per_m;
  const auto& ki = m.current_stiffness_n_per_a;
  set("position_stiffness_n_per_m", 0.5 * (kx[0] + kx[1]),
      ": D " + std::to_string(kx[0]) + ", ND " + std::to_string(kx[1]) + " N/m)");
  set("current_stiffness_n_per_a", 0.5 * (ki[0] + ki[1]),
      ": D " + std::to_string(ki[0]) + ", ND " + std::to_string(ki[1]) + " N/A)");
  set("current_loop_bandwidth_rad_s", m.actuator_bandwidth_rad_s, ")");
  return out;
}

/// What the fit held fixed and where it came from: force-to-displacement FRFs determine K/m, not m.
json held_json(const db::ModelRecord& model, const rt::model::MachineParameters& m) {
  // The model's provenance names each parameter's source ("measured" with the note of
  // config/machine.json, "operator:<name>" for PUT /api/model) and carries through identified versions.
  const auto provenance = [&](const char* key) -> json {
    const json& p = model.provenance;
    return p.is_object() && p.contains(key) ? p[key] : json(nullptr);
  };
  return {{"mass_kg", m.mass_kg},
          {"mass_provenance", provenance("mass_kg")},
          {"transverse_inertia_kgm2", m.transverse_inertia_kgm2},
          {"bearing_planes_m", {m.a_m, m.b_m}},
          {"sensor_planes_m", {m.c_m, m.d_m}},
          {"from_model", {{"id", model.id}, {"name", model.name}, {"version", model.version}}},
          {"note", "the FRF determines K_x/m and K_i/m only: the fit holds the rigid-body data at this model's; a "
                   "rotor of another mass shows as K_x and K_i off by the mass ratio"}};
}

}  // namespace

json retune_from_identification(AppContext& ctx, const RetuneInput& in, const std::string& actor) {
  const std::int64_t run_id = in.identification_run_id;
  const rt::ident::RetuneRequest& request = in.design;
  const std::string& name = in.name;

  db::RunRecord ident;
  try {
    ident = ctx.store->get_run(run_id);
  } catch (const db::NotFound&) {
    throw NotFound("no run " + std::to_string(run_id), "identification_run_id");
  }
  if (ident.kind != "identification")
    throw FieldError("identification_run_id", std::to_string(run_id), "is a " + ident.kind + " run, not an identification");
  if (ident.status == "running")
    throw Busy("identification run " + std::to_string(run_id) + " is still running", "identification_run_id");
  std::vector<rt::ident::FrfPoint> frf;
  std::vector<rt::ident::Matrix4cd> overlay;
  frf_points_from_rows(ctx.store->list_frf_points(run_id), frf, overlay);
  if (frf.size() < kMinFitFrequencies)
    throw FieldError("identification_run_id", std::to_string(run_id),
                     "has " + std::to_string(frf.size()) + " radial FRF frequencies; the fit needs at least " +
                         std::to_string(kMinFitFrequencies));
  if (!ident.model_id) throw FieldError("identification_run_id", std::to_string(run_id), "names no model");
  const db::ModelRecord parent = ctx.store->get_model(*ident.model_id);
  const rt::model::MachineParameters machine = cfg::parse_machine_parameters(parent.parameters);
  const int latency = ident.config.value("latency_cycles", 1);
  if (ctx.jobs) ctx.jobs->report_progress(0.1);

  // Fit, starting from the run's model and its mode estimate.
  rt::ident::FlexibleModelParameters start = rt::ident::flexible_parameters_from_machine(machine, latency);
  const json mode = ident.metrics.value("mode", json(nullptr));
  if (mode.is_object() && mode.value("found", false)) {
    start.bending_frequency_hz = mode["frequency_hz"].get<double>();
    start.bending_damping_ratio = std::clamp(mode["damping_ratio"].get<double>(), 1e-3, 0.1);
  }
  rt::ident::FitResult fit;
  try {
    fit = rt::ident::fit_model(frf, start);
  } catch (const std::invalid_argument& e) {
    throw Rejected(std::string("model fit failed: ") + e.what(), "identification_run_id");
  }
  if (ctx.jobs) ctx.jobs->report_progress(0.5);
  rt::ident::RetuneResult design;
  try {
    design = rt::ident::retune_lqr(fit.model, request);
  } catch (const std::invalid_argument& e) {
    throw Rejected(std::string("redesign refused: ") + e.what());
  } catch (const rt::design::DesignError& e) {
    throw Rejected(std::string("redesign failed: ") + e.what());
  }
  if (ctx.jobs) ctx.jobs->report_progress(0.8);
  std::vector<double> f;
  std::vector<rt::ident::Matrix4cd> g;
  for (const auto& p : frf) {
    f.push_back(p.frequency_hz);
    g.push_back(p.plant);
  }
  const json on_measured = peaks_json(rt::ident::predicted_input_sensitivity(design.gains, g, f), f);

  const json fit_json = {{"converged", fit.converged},
                         {"iterations", fit.iterations},
                         {"initial_rms", fit.initial_rms},
                         {"final_rms", fit.final_rms},
                         {"rms_log_error", fit.rms_log_error},
                         {"max_magnitude_error_db", fit.max_magnitude_error_db},
                         {"max_phase_error_deg", fit.max_phase_error_deg},
                         {"points", fit.points},
                         {"elements", fit.elements},
                         {"note", fit.note},
                         {"parameters", flexible_json(fit.model)},
                         {"initial_parameters", flexible_json(fit.initial)},
                         {"modal_gain", matrix_to_json(fit.modal_gain)},
                         {"held", held_json(parent, machine)}};
  // New model version (lineage rig_identified).
  json provenance = parent.provenance.is_object() ? parent.provenance : json::object();
  provenance["flexible_model"] = {{"source", "identified"}, {"identification_run_id", run_id}, {"parameters", flexible_json(fit.model)}};
  provenance["fit"] = {{"final_rms", fit.final_rms}, {"max_magnitude_error_db", fit.max_magnitude_error_db},
                       {"max_phase_error_deg", fit.max_phase_error_deg}, {"converged", fit.converged}};
  for (const char* key : {"position_stiffness_n_per_m", "current_stiffness_n_per_a", "current_loop_bandwidth_rad_s"})
    provenance[key] = {{"source", "identified"}, {"note", "fit to the FRF of run " + std::to_string(run_id)}};
  const db::ModelRecord model = ctx.store->create_model(kIdentifiedLineage, identified_parameters(parent.parameters, fit.model, run_id),
                                                        provenance, parent.id);

  // New gain set on it; the axial PID of the gain set used during the identification.
  db::GainSetInput input;
  input.model_id = model.id;
  input.name = name;
  input.method = "lqr_flexible";
  input.inputs = {{"identification_run_id", run_id},
                  {"max_output_deviation_m", request.max_output_deviation_m},
                  {"max_input_a", request.max_input_a},
                  {"integral_weight", request.integral_weight},
                  {"integrator_gain_s", request.integrator_gain_s},
                  {"observer_input_noise_a", request.observer_input_noise_a},
                  {"observer_sensor_noise_m", request.observer_sensor_noise_m}};
  input.matrices = stored_gain_set_matrices(design.gains);
  if (ident.gain_set_id) {
    const auto used = ctx.store->get_gain_set(*ident.gain_set_id);
    if (used.matrices.contains("axial")) input.matrices["axial"] = used.matrices["axial"];
  }
  input.closed_loop_poles = complex_vector_to_json(design.controller_poles);
  input.observer_poles = complex_vector_to_json(design.observer_poles);
  input.stable = design.stable;
  const json predicted = peaks_json(design.input_sensitivity, design.frequencies_hz);
  input.verdict = {{"spectral_radius", design.controller_spectral_radius},
                   {"observer_spectral_radius", design.observer_spectral_radius},
                   {"dare_relative_residual", design.dare_relative_residual},
                   {"predicted", predicted},
                   {"predicted_on_measured", on_measured},
                   {"identification_run_id", run_id}};
  const db::GainSetRecord gs = ctx.store->create_gain_set(input);

  const auto limits = rt::ident::iso14839_3_sensitivity_limits();
  json design_json = predicted;
  design_json.update({{"stable", design.stable},
                      {"controller_spectral_radius", design.controller_spectral_radius},
                      {"observer_spectral_radius", design.observer_spectral_radius},
                      {"dare_relative_residual", design.dare_relative_residual},
                      {"closed_loop_poles", input.closed_loop_poles},
                      {"observer_poles", input.observer_poles},
                      {"limits", {{"ab", limits.ab}, {"bc", limits.bc}, {"cd", limits.cd}}},
                      {"source", limits.source},
                      {"predicted_on_measured", on_measured}});
  json out = {{"model_id", model.id}, {"gainset_id", gs.id}, {"identification_run_id", run_id},
              {"fit", fit_json}, {"design", design_json}, {"gainset", gain_set_json(gs, false)}};

  db::RunStart retune_run;
  retune_run.kind = "retune";
  retune_run.model_id = model.id;
  retune_run.gain_set_id = gs.id;
  retune_run.parent_run_id = run_id;
  retune_run.config = {{"request", input.inputs}, {"actor", actor}};
  retune_run.software_version = kSoftwareVersion;
  const auto run = ctx.store->begin_run(retune_run);
  out["run_id"] = run.id;
  ctx.store->finish_run(run.id, "completed", out);
  ctx.log_event("gain_set", actor, {{"action", "retuned"}, {"gain_set_id", gs.id}, {"model_id", model.id},
                                    {"stable", design.stable}, {"worst_peak", predicted["worst_peak"]}}, run.id);
  return out;
}

}  // namespace server::app
