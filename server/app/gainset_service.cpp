#include "server/app/gainset_service.hpp"

#include "rt/design/analysis.hpp"
#include "rt/design/design_error.hpp"
#include "rt/design/gain_set_conversion.hpp"
#include "rt/model/discretisation.hpp"
#include "rt/model/radial_model.hpp"
#include "server/app/json_matrix.hpp"
#include "server/app/app_context.hpp"
#include "server/app/errors.hpp"

namespace server::app {

using nlohmann::json;

namespace {
Eigen::MatrixXd stored(const db::GainSetRecord& g, const char* key) {
  if (!g.matrices.contains(key))
    throw Rejected("gain set " + std::to_string(g.id) + " has no matrix '" + key + "'", key);
  return matrix_from_json(g.matrices[key], key);
}
}  // namespace

StabilityVerdict check_gain_set_on_model(const db::GainSetRecord& g, const rt::model::MachineParameters& plant) {
  const auto model = rt::model::build_radial_model(plant);
  const auto d = rt::model::discretise_zoh(model.continuous, plant.sample_time_s);
  rt::design::ControllerMatrices controller{stored(g, "Phi"), stored(g, "Gamma"), stored(g, "C"), stored(g, "K"),
                                            stored(g, "K_I"),  stored(g, "L"),     g.matrices.value("integrator_gain_s", 1.0)};
  Eigen::MatrixXd a;
  try {
    a = rt::design::closed_loop_matrix(d.phi, d.gamma, d.c, controller);
  } catch (const rt::design::DesignError&) {
    throw Rejected("gain set " + std::to_string(g.id) + " does not fit the current model's dimensions");
  }
  StabilityVerdict v;
  v.spectral_radius = spectral_radius(a);
  v.stable = v.spectral_radius < 1.0;
  return v;
}

rt::control::RadialGainSet radial_gain_set_from_record(const db::GainSetRecord& g) {
  try {
    return rt::design::make_radial_gain_set(stored(g, "Phi"), stored(g, "Gamma"), stored(g, "C"), stored(g, "K"),
                                            stored(g, "K_I"), stored(g, "L"), g.matrices.value("sample_time_s", 50e-6),
                                            g.matrices.value("integrator_gain_s", 1.0));
  } catch (const rt::design::DesignError&) {
    throw Rejected("gain set " + std::to_string(g.id) + " matrices do not form a 4-input, 4-output runtime gain set");
  }
}

json stored_gain_set_matrices(const rt::control::RadialGainSet& gains) {
  const int n = gains.n_states;
  return {{"K", matrix_to_json(gains.k.topLeftCorner(4, n))},
          {"K_I", matrix_to_json(gains.k_i)},
          {"L", matrix_to_json(gains.l.topLeftCorner(n, 4))},
          {"Phi", matrix_to_json(gains.phi.topLeftCorner(n, n))},
          {"Gamma", matrix_to_json(gains.gamma.topLeftCorner(n, 4))},
          {"C", matrix_to_json(gains.c.topLeftCorner(4, n))},
          {"sample_time_s", gains.sample_time_s},
          {"integrator_gain_s", gains.integrator_gain_s}};
}

json stored_axial_gains(const rt::control::AxialPidGains& axial) {
  return {{"k_p_a_per_m", axial.k_p_a_per_m},
          {"k_i_a_per_m_s", axial.k_i_a_per_m_s},
          {"k_d_a_s_per_m", axial.k_d_a_s_per_m},
          {"derivative_filter_s", axial.derivative_filter_s}};
}

rt::control::AxialPidGains axial_gains_from_record(const db::GainSetRecord& g) {
  rt::control::AxialPidGains a;
  const json ax = g.matrices.value("axial", json::object());
  a.k_p_a_per_m = ax.value("k_p_a_per_m", 0.0);
  a.k_i_a_per_m_s = ax.value("k_i_a_per_m_s", 0.0);
  a.k_d_a_s_per_m = ax.value("k_d_a_s_per_m", 0.0);
  a.derivative_filter_s = ax.value("derivative_filter_s", 0.0);
  a.sample_time_s = g.matrices.value("sample_time_s", 50e-6);
  return a;
}

json gain_set_json(const db::GainSetRecord& r, bool with_matrices) {
  json out = {{"id", r.id},
              {"model_id", r.model_id},
              {"name", r.name},
              {"version", r.version},
              {"method", r.method},
              {"inputs", r.inputs},
              {"closed_loop_poles", r.closed_loop_poles},
              {"observer_poles", r.observer_poles},
              {"stable", r.stable},
              {"verdict", r.verdict},
              {"created", iso_time(r.created_ns)},
              {"in_use", r.in_use},
              {"active", r.active}};
  if (with_matrices) {
    for (const char* key : {"K", "K_I", "L", "Phi", "Gamma", "C", "axial", "sample_time_s", "integrator_gain_s"})
      if (r.matrices.contains(key)) out[key] = r.matrices[key];
  }
  return out;
}

}  // namespace server::app
