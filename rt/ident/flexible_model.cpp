#include "rt/ident/flexible_model.hpp"

#include <cmath>
#include <complex>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <Eigen/LU>

#include "rt/model/discretisation.hpp"
#include "rt/model/radial_model.hpp"
#include "rt/model/rigid_rotor.hpp"

namespace rt::ident {

namespace {
void check_positive(const char* field, double v) {
  if (!std::isfinite(v) || v <= 0.0) {
    std::ostringstream os;
    os << field << " = " << v << ": must be finite and > 0";
    throw std::invalid_argument(os.str());
  }
}
void check_finite(const char* field, double v) {
  if (!std::isfinite(v)) {
    std::ostringstream os;
    os << field << " = " << v << ": must be finite";
    throw std::invalid_argument(os.str());
  }
}
}  // namespace

FlexibleModelParameters flexible_parameters_from_machine(const rt::model::MachineParameters& m, int latency) {
  FlexibleModelParameters p;
  p.machine = m;
  p.position_stiffness_n_per_m = {m.position_stiffness_n_per_m, m.position_stiffness_n_per_m};
  p.current_stiffness_n_per_a = {m.current_stiffness_n_per_a, m.current_stiffness_n_per_a};
  p.actuator_bandwidth_rad_s = m.current_loop_bandwidth_rad_s;
  p.latency_cycles = latency;
  return p;
}

rt::model::ContinuousStateSpace build_flexible_continuous(const FlexibleModelParameters& p) {
  for (int e = 0; e < 2; ++e) {
    check_positive(e ? "position_stiffness_n_per_m[ND]" : "position_stiffness_n_per_m[D]", p.position_stiffness_n_per_m[e]);
    check_positive(e ? "current_stiffness_n_per_a[ND]" : "current_stiffness_n_per_a[D]", p.current_stiffness_n_per_a[e]);
    check_finite(e ? "shape_bearing[ND]" : "shape_bearing[D]", p.shape_bearing[e]);
    check_finite(e ? "shape_sensor[ND]" : "shape_sensor[D]", p.shape_sensor[e]);
  }
  check_positive("actuator_bandwidth_rad_s", p.actuator_bandwidth_rad_s);
  check_positive("bending_frequency_hz", p.bending_frequency_hz);
  if (!std::isfinite(p.bending_damping_ratio) || p.bending_damping_ratio < 0.0 || p.bending_damping_ratio >= 1.0)
    throw std::invalid_argument("bending_damping_ratio = " + std::to_string(p.bending_damping_ratio) + ": must be in [0, 1)");
  if (!std::isfinite(p.actuator_delay_s) || p.actuator_delay_s < 0.0 || p.actuator_delay_s > p.machine.sample_time_s)
    throw std::invalid_argument("actuator_delay_s = " + std::to_string(p.actuator_delay_s) + ": must be in [0, sample_time_s]");
  if (p.latency_cycles < 0 || p.latency_cycles > 4)
    throw std::invalid_argument("latency_cycles = " + std::to_string(p.latency_cycles) + ": must be 0..4");

  const rt::model::RigidRotorModel rigid = rt::model::build_rigid_rotor(p.machine, 0.0);
  Eigen::Matrix<double, 4, 2> phi_a = Eigen::Matrix<double, 4, 2>::Zero(), phi_c = phi_a;
  for (int e = 0; e < 2; ++e) {
    phi_a(2 * e, 0) = phi_a(2 * e + 1, 1) = p.shape_bearing[e];
    phi_c(2 * e, 0) = phi_c(2 * e + 1, 1) = p.shape_sensor[e];
  }
  Eigen::Matrix<double, 4, 6> t_g, t_sg;
  t_g << rigid.bearing_transform, phi_a;
  t_sg << rigid.sensor_transform, phi_c;
  Eigen::Vector4d kx, ki;
  kx << p.position_stiffness_n_per_m[0], p.position_stiffness_n_per_m[0], p.position_stiffness_n_per_m[1],
      p.position_stiffness_n_per_m[1];
  ki << p.current_stiffness_n_per_a[0], p.current_stiffness_n_per_a[0], p.current_stiffness_n_per_a[1],
      p.current_stiffness_n_per_a[1];
  Eigen::Matrix<double, 6, 6> m_g = Eigen::Matrix<double, 6, 6>::Identity();
  m_g.topLeftCorner<4, 4>() = rigid.mass_matrix;
  const double wf = 2.0 * std::numbers::pi * p.bending_frequency_hz;
  Eigen::Matrix<double, 6, 6> d_g = Eigen::Matrix<double, 6, 6>::Zero(), k_g = d_g;
  d_g(4, 4) = d_g(5, 5) = 2.0 * p.bending_damping_ratio * wf;
  k_g(4, 4) = k_g(5, 5) = wf * wf;
  const Eigen::Matrix<double, 6, 6> m_inv = m_g.inverse();
  // M ξ̈ = −D ξ̇ − (K_g − T_gᵀ K_x T_g) ξ + T_gᵀ K_i i
  const Eigen::Matrix<double, 6, 6> stiffness = k_g - t_g.transpose() * kx.asDiagonal() * t_g;
  const Eigen::Matrix<double, 6, 4> force_in = t_g.transpose() * ki.asDiagonal();

  rt::model::ContinuousStateSpace c;
  c.a = Eigen::MatrixXd::Zero(kFlexibleStates, kFlexibleStates);
  c.b = Eigen::MatrixXd::Zero(kFlexibleStates, 4);
  c.c = Eigen::MatrixXd::Zero(4, kFlexibleStates);
  const double wbw = p.actuator_bandwidth_rad_s;
  c.a.topLeftCorner<4, 4>() = -wbw * Eigen::Matrix4d::Identity();
  c.b.topRows<4>() = wbw * Eigen::Matrix4d::Identity();
  c.a.block<6, 6>(4, 10) = Eigen::Matrix<double, 6, 6>::Identity();
  c.a.block<6, 4>(10, 0) = m_inv * force_in;
  c.a.block<6, 6>(10, 4) = -m_inv * stiffness;
  c.a.block<6, 6>(10, 10) = -m_inv * d_g;
  c.c.block<4, 6>(0, 4) = t_sg;
  return c;
}

rt::model::DiscreteStateSpace build_flexible_discrete(const FlexibleModelParameters& p) {
  const rt::model::DiscreteStateSpace plant = rt::model::discretise_zoh(build_flexible_continuous(p), p.machine.sample_time_s);
  if (p.latency_cycles == 0) return plant;
  const int n = kFlexibleStates, nd = 4 * p.latency_cycles, total = n + nd;
  rt::model::DiscreteStateSpace d;
  d.sample_time_s = plant.sample_time_s;
  d.phi = Eigen::MatrixXd::Zero(total, total);
  d.gamma = Eigen::MatrixXd::Zero(total, 4);
  d.c = Eigen::MatrixXd::Zero(4, total);
  d.phi.topLeftCorner(n, n) = plant.phi;
  // delay chain: w₁(k+1) = u(k), w_{l+1}(k+1) = w_l(k); the plant sees w_L
  d.gamma.block(n, 0, 4, 4) = Eigen::Matrix4d::Identity();
  for (int l = 1; l < p.latency_cycles; ++l) d.phi.block(n + 4 * l, n + 4 * (l - 1), 4, 4) = Eigen::Matrix4d::Identity();
  d.phi.block(0, n + 4 * (p.latency_cycles - 1), n, 4) = plant.gamma;
  d.c.leftCols(n) = plant.c;
  return d;
}

std::vector<Matrix4cd> discrete_frf(const rt::model::DiscreteStateSpace& d, int extra_delay_cycles,
                                    const std::vector<double>& frequencies_hz) {
  std::vector<Matrix4cd> out;
  out.reserve(frequencies_hz.size());
  const Eigen::Index n = d.phi.rows();
  const Eigen::MatrixXcd phi = d.phi.cast<std::complex<double>>();
  const Eigen::MatrixXcd gamma = d.gamma.cast<std::complex<double>>();
  const Eigen::MatrixXcd c = d.c.cast<std::complex<double>>();
  for (double f : frequencies_hz) {
    const std::complex<double> z = std::polar(1.0, 2.0 * std::numbers::pi * f * d.sample_time_s);
    const Eigen::MatrixXcd m = z * Eigen::MatrixXcd::Identity(n, n) - phi;
    Matrix4cd g = c * m.partialPivLu().solve(gamma);
    g *= std::pow(z, -extra_delay_cycles);
    out.push_back(g);
  }
  return out;
}

std::vector<Matrix4cd> flexible_frf(const FlexibleModelParameters& p, const std::vector<double>& frequencies_hz) {
  FlexibleModelParameters q = p;
  const int latency = q.latency_cycles;
  q.latency_cycles = 0;
  std::vector<Matrix4cd> g = discrete_frf(build_flexible_discrete(q), latency, frequencies_hz);
  if (p.actuator_delay_s != 0.0)
    for (std::size_t k = 0; k < g.size(); ++k)
      g[k] *= std::polar(1.0, -2.0 * std::numbers::pi * frequencies_hz[k] * p.actuator_delay_s);
  return g;
}

std::vector<Matrix4cd> design_model_frf(const rt::model::MachineParameters& machine, int latency_cycles,
                                        const std::vector<double>& frequencies_hz) {
  const rt::model::RadialModel model = rt::model::build_radial_model(machine, 0.0);
  return discrete_frf(rt::model::discretise_zoh(model.continuous, machine.sample_time_s), latency_cycles, frequencies_hz);
}

}  // namespace rt::ident
