#include "rt/design/gain_set_conversion.hpp"

#include "rt/design/design_error.hpp"

namespace rt::design {

rt::control::RadialGainSet make_radial_gain_set(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma,
                                                const Eigen::MatrixXd& c, const Eigen::MatrixXd& k,
                                                const Eigen::MatrixXd& k_i, const Eigen::MatrixXd& l,
                                                double sample_time_s, double integrator_gain_s) {
  using rt::control::kRadialInputs;
  using rt::control::kRadialOutputs;
  const Eigen::Index n = phi.rows();
  if (n == 0 || n > rt::control::kMaxEstimatorStates) {
    throw DesignError(DesignErrorCode::dimension_mismatch, "n_states",
                      "= " + std::to_string(n) + ": must lie in [1, " +
                          std::to_string(rt::control::kMaxEstimatorStates) + "]");
  }
  if (phi.cols() != n || gamma.rows() != n || gamma.cols() != kRadialInputs || c.rows() != kRadialOutputs ||
      c.cols() != n || k.rows() != kRadialInputs || k.cols() != n || k_i.rows() != kRadialInputs ||
      k_i.cols() != kRadialOutputs || l.rows() != n || l.cols() != kRadialOutputs) {
    throw DesignError(DesignErrorCode::dimension_mismatch, "design", "needs 4 inputs, 4 outputs and consistent K, K_I, L");
  }
  rt::control::RadialGainSet set;
  set.n_states = static_cast<int>(n);
  set.sample_time_s = sample_time_s;
  set.integrator_gain_s = integrator_gain_s;
  set.phi = phi;
  set.gamma = gamma;
  set.c = c;
  set.k = k;
  set.k_i = k_i;
  set.l = l;
  return set;
}

rt::control::RadialGainSet to_radial_gain_set(const RadialDesign& design) {
  return make_radial_gain_set(design.discrete.phi, design.discrete.gamma, design.discrete.c, design.k, design.k_i,
                              design.l, design.sample_time_s, design.request.integrator_gain_s);
}

rt::control::AxialPidGains to_axial_pid_gains(const AxialPidDesign& design, double sample_time_s) {
  if (!(sample_time_s > 0.0) || !std::isfinite(sample_time_s)) {
    throw DesignError(DesignErrorCode::invalid_input, "sample_time_s", "must be finite and > 0");
  }
  rt::control::AxialPidGains gains;
  gains.k_p_a_per_m = design.k_p_a_per_m;
  gains.k_i_a_per_m_s = design.k_i_a_per_m_s;
  gains.k_d_a_s_per_m = design.k_d_a_s_per_m;
  gains.derivative_filter_s = design.derivative_filter_s;
  gains.sample_time_s = sample_time_s;
  return gains;
}

}  // namespace rt::design
