#include "rt/design/gain_set_conversion.hpp"

#include "rt/design/design_error.hpp"

namespace rt::design {

rt::control::RadialGainSet to_radial_gain_set(const RadialDesign& design) {
  const Eigen::Index n = design.discrete.phi.rows();
  if (n == 0 || n > rt::control::kMaxEstimatorStates) {
    throw DesignError(DesignErrorCode::dimension_mismatch, "n_states",
                      "= " + std::to_string(n) + ": must lie in [1, " +
                          std::to_string(rt::control::kMaxEstimatorStates) + "]");
  }
  if (design.discrete.gamma.cols() != rt::control::kRadialInputs ||
      design.discrete.c.rows() != rt::control::kRadialOutputs || design.k.rows() != rt::control::kRadialInputs ||
      design.k.cols() != n || design.k_i.rows() != rt::control::kRadialInputs ||
      design.k_i.cols() != rt::control::kRadialOutputs || design.l.rows() != n ||
      design.l.cols() != rt::control::kRadialOutputs) {
    throw DesignError(DesignErrorCode::dimension_mismatch, "design", "needs 4 inputs, 4 outputs and consistent K, K_I, L");
  }
  rt::control::RadialGainSet set;
  set.n_states = static_cast<int>(n);
  set.sample_time_s = design.sample_time_s;
  set.integrator_gain_s = design.request.integrator_gain_s;
  set.phi = design.discrete.phi;
  set.gamma = design.discrete.gamma;
  set.c = design.discrete.c;
  set.k = design.k;
  set.k_i = design.k_i;
  set.l = design.l;
  return set;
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
