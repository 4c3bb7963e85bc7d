#include "rt/design/axial_pid.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>

#include "rt/design/design_error.hpp"
#include "rt/model/axial_model.hpp"

namespace rt::design {

AxialPidDesign design_axial_pid(const rt::model::AxialBearingParameters& axial, const AxialPidRequest& request_in) {
  (void)rt::model::build_axial_model(axial);  // validates the axial parameters (throws invalid_argument)
  AxialPidDesign design;
  design.request = request_in;
  const double m = axial.mass_kg;
  const double kx = axial.position_stiffness_n_per_m;
  const double ki = axial.current_stiffness_n_per_a;
  design.open_loop_pole_rad_s = std::sqrt(kx / m);
  if (!std::isfinite(design.request.bandwidth_rad_s)) {
    throw DesignError(DesignErrorCode::invalid_input, "bandwidth_rad_s", "must be finite");
  }
  if (design.request.bandwidth_rad_s <= 0.0) design.request.bandwidth_rad_s = 2.0 * design.open_loop_pole_rad_s;
  const double n_ratio = design.request.derivative_filter_ratio;
  if (!std::isfinite(n_ratio) || n_ratio < 2.0 || n_ratio > 1000.0) {
    throw DesignError(DesignErrorCode::invalid_input, "derivative_filter_ratio",
                      "= " + std::to_string(n_ratio) + ": must lie in [2, 1000]");
  }
  const double w = design.request.bandwidth_rad_s;
  if (w < design.open_loop_pole_rad_s) {
    throw DesignError(DesignErrorCode::invalid_input, "bandwidth_rad_s",
                      "= " + std::to_string(w) + ": must be at least the unstable pole sqrt(K_x/m) = " +
                          std::to_string(design.open_loop_pole_rad_s) + " rad/s");
  }
  design.k_d_a_s_per_m = 3.0 * m * w / ki;
  design.k_p_a_per_m = (3.0 * m * w * w + kx) / ki;
  design.k_i_a_per_m_s = m * w * w * w / ki;
  design.derivative_filter_s = 1.0 / (n_ratio * w);

  // Filtered loop: mτ s⁴ + m s³ + (K_i(k_p τ + k_d) − K_x τ) s² + (K_i(k_p + k_i τ) − K_x) s + K_i k_i.
  const double tau = design.derivative_filter_s;
  const double c4 = m * tau;
  const double c3 = m;
  const double c2 = ki * (design.k_p_a_per_m * tau + design.k_d_a_s_per_m) - kx * tau;
  const double c1 = ki * (design.k_p_a_per_m + design.k_i_a_per_m_s * tau) - kx;
  const double c0 = ki * design.k_i_a_per_m_s;
  Eigen::Matrix4d companion = Eigen::Matrix4d::Zero();
  companion(0, 0) = -c3 / c4;
  companion(0, 1) = -c2 / c4;
  companion(0, 2) = -c1 / c4;
  companion(0, 3) = -c0 / c4;
  companion(1, 0) = companion(2, 1) = companion(3, 2) = 1.0;
  const Eigen::Vector4cd roots = companion.eigenvalues();
  for (int i = 0; i < 4; ++i) {
    design.closed_loop_poles.push_back(roots(i));
    if (!(roots(i).real() < 0.0)) {
      throw DesignError(DesignErrorCode::unstable_result, "derivative_filter_ratio",
                        "the filtered axial loop is unstable (pole real part " + std::to_string(roots(i).real()) +
                            " rad/s); raise the ratio");
    }
  }
  return design;
}

}  // namespace rt::design
