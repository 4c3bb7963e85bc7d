#include "server/app/design_service.hpp"

#include "db/store.hpp"
#include "rt/design/analysis.hpp"
#include "rt/design/axial_pid.hpp"
#include "rt/design/gain_set_conversion.hpp"
#include "server/app/gainset_service.hpp"
#include "server/app/json_matrix.hpp"
#include "server/jobs/job_pool.hpp"

namespace server::app {

using nlohmann::json;

namespace {
json complex_list_json(const std::vector<std::complex<double>>& v) {
  json out = json::array();
  for (auto z : v) out.push_back(complex_to_json(z));
  return out;
}
}  // namespace

db::GainSetRecord create_design(AppContext& ctx, const CurrentModel& model, rt::design::DesignMethod method,
                                const std::string& method_name, const rt::design::RadialDesignRequest& request,
                                const std::string& name, const std::string& actor) {
  // The design itself (DesignError → 422 naming the field).
  const auto design = rt::design::design_radial(model.parameters, request);
  const auto analysis = rt::design::analyse_closed_loop(design);
  const auto axial = rt::design::design_axial_pid(model.parameters.axial);
  const auto gains = rt::design::to_radial_gain_set(design);  // must fit the runtime's bounded matrices
  jobs::JobPool::check_stop();  // cancelled or past its time limit during the design: store nothing

  db::GainSetInput input;
  input.model_id = model.record.id;
  input.name = name;
  input.method = method_name;
  input.inputs = {{"m_n", design.request.max_output_deviation_m},
                  {"u_max_a", design.request.max_input_a},
                  {"integral_weight", design.request.integral_weight},
                  {"integrator_gain_s", design.request.integrator_gain_s},
                  {"observer_method", rt::design::to_string(design.request.observer_method)},
                  {"placement_method", rt::design::to_string(design.request.placement_method)}};
  if (design.observer_method == rt::design::ObserverMethod::kalman) {
    input.inputs["observer_process_noise_a"] = design.request.observer_process_noise_a;
    input.inputs["observer_sensor_noise_m"] = design.request.observer_sensor_noise_m;
  } else {
    input.inputs["observer_factor"] = design.request.observer_factor;
  }
  if (method == rt::design::DesignMethod::pole_placement)
    input.inputs["poles"] = complex_list_json(design.request.requested_poles);
  if (!design.request.requested_observer_poles.empty())
    input.inputs["observer_poles"] = complex_list_json(design.request.requested_observer_poles);
  input.matrices = stored_gain_set_matrices(gains);
  input.matrices["axial"] = stored_axial_gains(rt::design::to_axial_pid_gains(axial, design.sample_time_s));
  if (design.q.size() > 0) {
    input.matrices["Q_diag"] = matrix_to_json(design.q.diagonal());
    input.matrices["R_diag"] = matrix_to_json(design.r.diagonal());
  }
  input.closed_loop_poles = complex_vector_to_json(design.closed_loop_poles);
  input.observer_poles = complex_vector_to_json(design.observer_poles);
  input.stable = analysis.stable;
  input.verdict = {{"spectral_radius", design.spectral_radius},
                   {"observer_spectral_radius", design.observer_spectral_radius},
                   {"closed_loop_spectral_radius", analysis.spectral_radius},
                   {"dare_relative_residual", design.dare_relative_residual},
                   {"dare_reciprocal_condition", design.dare_reciprocal_condition},
                   {"controller_eigenvector_condition", design.controller_eigenvector_condition},
                   {"controller_max_pole_error", design.controller_max_pole_error},
                   {"observer_eigenvector_condition", design.observer_eigenvector_condition},
                   {"observer_max_pole_error", design.observer_max_pole_error},
                   {"placement_method_used", rt::design::to_string(design.placement_method_used)},
                   {"observer_method", rt::design::to_string(design.observer_method)},
                   {"observer_method_used", rt::design::to_string(design.observer_method_used)},
                   {"observer_dare_relative_residual", design.observer_dare_relative_residual},
                   {"checked_on_model_id", model.record.id}};
  auto record = ctx.store->create_gain_set(input);
  ctx.log_event("gain_set", actor, {{"action", "designed"}, {"gain_set_id", record.id}, {"method", record.method}, {"stable", record.stable}});
  return record;
}

}  // namespace server::app
