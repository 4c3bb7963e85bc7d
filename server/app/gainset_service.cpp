#include "server/app/gainset_service.hpp"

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
  const Eigen::MatrixXd phi_g = stored(g, "Phi"), gamma_g = stored(g, "Gamma"), c_g = stored(g, "C");
  const Eigen::MatrixXd k = stored(g, "K"), k_i = stored(g, "K_I"), l = stored(g, "L");
  const double gain = g.matrices.value("integrator_gain_s", 1.0);
  const Eigen::Index n = d.phi.rows(), ng = phi_g.rows(), p = d.c.rows();
  if (ng != k.cols() || l.rows() != ng || k_i.rows() != d.gamma.cols() || d.c.cols() != n || c_g.rows() != p)
    throw Rejected("gain set " + std::to_string(g.id) + " does not fit the current model's dimensions");
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n + ng + p, n + ng + p);
  a.block(0, 0, n, n) = d.phi;
  a.block(0, n, n, ng) = -d.gamma * k;
  a.block(0, n + ng, n, p) = -d.gamma * k_i;
  a.block(n, 0, ng, n) = l * d.c;
  a.block(n, n, ng, ng) = phi_g - gamma_g * k - l * c_g;
  a.block(n, n + ng, ng, p) = -gamma_g * k_i;
  a.block(n + ng, 0, p, n) = gain * d.c;
  a.block(n + ng, n + ng, p, p) = Eigen::MatrixXd::Identity(p, p);
  StabilityVerdict v;
  v.spectral_radius = spectral_radius(a);
  v.stable = v.spectral_radius < 1.0;
  return v;
}

rt::control::RadialGainSet radial_gain_set_from_record(const db::GainSetRecord& g) {
  const Eigen::MatrixXd phi = stored(g, "Phi"), gamma = stored(g, "Gamma"), c = stored(g, "C");
  const Eigen::MatrixXd k = stored(g, "K"), k_i = stored(g, "K_I"), l = stored(g, "L");
  const int n = static_cast<int>(phi.rows());
  if (n < 1 || n > rt::control::kMaxEstimatorStates || phi.cols() != n || gamma.rows() != n ||
      gamma.cols() != 4 || c.rows() != 4 || c.cols() != n || k.rows() != 4 || k.cols() != n ||
      k_i.rows() != 4 || k_i.cols() != 4 || l.rows() != n || l.cols() != 4)
    throw Rejected("gain set " + std::to_string(g.id) + " matrices do not form a 4-input, 4-output runtime gain set");
  rt::control::RadialGainSet out;
  out.n_states = n;
  out.sample_time_s = g.matrices.value("sample_time_s", 50e-6);
  out.integrator_gain_s = g.matrices.value("integrator_gain_s", 1.0);
  out.phi = phi;
  out.gamma = gamma;
  out.c = c;
  out.k = k;
  out.k_i = k_i;
  out.l = l;
  return out;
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
