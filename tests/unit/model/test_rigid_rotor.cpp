// Rigid rotor and full model against closed forms (symmetric rotor of Table 1).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <vector>

#include "rt/model/axial_model.hpp"
#include "rt/model/radial_model.hpp"
#include "rt/model/rigid_rotor.hpp"

namespace {

using rt::model::MachineParameters;

std::vector<double> sorted_real_parts(const Eigen::VectorXcd& values) {
  std::vector<double> out;
  for (Eigen::Index i = 0; i < values.size(); ++i) out.push_back(values(i).real());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(RigidRotor, OpenLoopPolesMatchClosedForms) {
  const MachineParameters p;  // Table 1
  const auto rotor = rt::model::build_rigid_rotor(p);
  const Eigen::VectorXcd poles = Eigen::MatrixXd(rotor.a).eigenvalues();
  const double translation = std::sqrt(2.0 * p.position_stiffness_n_per_m / p.mass_kg);
  const double tilt = std::sqrt(2.0 * p.position_stiffness_n_per_m * p.a_m * p.a_m / p.transverse_inertia_kgm2);
  // The design card's numbers: 339.7 rad/s (54 Hz) and 258.7 rad/s (41 Hz).
  EXPECT_NEAR(translation, 339.7, 0.05);
  EXPECT_NEAR(tilt, 258.7, 0.05);
  const auto re = sorted_real_parts(poles);
  const std::vector<double> expected = {-translation, -translation, -tilt, -tilt, tilt, tilt, translation, translation};
  ASSERT_EQ(re.size(), expected.size());
  for (std::size_t i = 0; i < re.size(); ++i) EXPECT_NEAR(re[i], expected[i], 1e-9 * translation) << i;
  for (Eigen::Index i = 0; i < poles.size(); ++i) EXPECT_NEAR(poles(i).imag(), 0.0, 1e-9);
}

TEST(RigidRotor, TransformsFollowTheStatedSignConvention) {
  const MachineParameters p;
  const auto rotor = rt::model::build_rigid_rotor(p);
  // Pure tilt α_y = 1 mrad: x(z) = x + z α_y, so the D-end bearing (z = −a) moves to −a·1e-3.
  Eigen::Vector4d q(0, 0, 0, 1e-3);
  const Eigen::Vector4d qb = rotor.bearing_transform * q;
  EXPECT_DOUBLE_EQ(qb(0), -p.a_m * 1e-3);
  EXPECT_DOUBLE_EQ(qb(2), p.b_m * 1e-3);
  EXPECT_DOUBLE_EQ(qb(1), 0.0);
  q << 0, 0, 1e-3, 0;  // α_x moves y: y(z) = y + z α_x
  const Eigen::Vector4d qs = rotor.sensor_transform * q;
  EXPECT_DOUBLE_EQ(qs(1), -p.c_m * 1e-3);
  EXPECT_DOUBLE_EQ(qs(3), p.d_m * 1e-3);
  // C_r maps bearing-plane positions to sensors: a pure translation is seen unchanged.
  Eigen::Matrix<double, 8, 1> state = Eigen::Matrix<double, 8, 1>::Zero();
  state.head<4>() << 1e-5, 2e-5, 1e-5, 2e-5;
  const Eigen::Vector4d y = rotor.c * state;
  EXPECT_NEAR((y - state.head<4>()).norm(), 0.0, 1e-18);
}

TEST(RigidRotor, BearingMassMatrixPreservesKineticEnergy) {
  MachineParameters p;
  p.b_m = 0.09;  // asymmetric, so the check is not trivial
  p.d_m = 0.2;
  const auto rotor = rt::model::build_rigid_rotor(p);
  const Eigen::Vector4d q_dot(0.1, -0.2, 0.3, 0.05);
  const Eigen::Vector4d qb_dot = rotor.bearing_transform * q_dot;
  const double energy_cm = 0.5 * q_dot.dot(rotor.mass_matrix * q_dot);
  const double energy_b = 0.5 * qb_dot.dot(rotor.bearing_mass_matrix * qb_dot);
  EXPECT_NEAR(energy_b, energy_cm, 1e-12 * energy_cm);
}

TEST(RigidRotor, GyroscopicSplitMatchesClosedForm) {
  const MachineParameters p;
  const double speed = 2000.0;  // rad/s
  const auto rotor = rt::model::build_rigid_rotor(p, speed);
  // Symmetric rotor: the tilt plane decouples, J λ² ∓ j J_p Ω λ − k_c = 0, k_c = 2 K_x a².
  const double j = p.transverse_inertia_kgm2, jp = p.polar_inertia_kgm2;
  const double kc = 2.0 * p.position_stiffness_n_per_m * p.a_m * p.a_m;
  std::vector<std::complex<double>> expected;
  for (const double sign : {1.0, -1.0}) {
    const std::complex<double> b(0.0, sign * jp * speed);  // J λ² + b λ − k_c = 0 with b = ±j J_p Ω
    const std::complex<double> root = std::sqrt(b * b + 4.0 * j * kc);
    expected.push_back((-b + root) / (2.0 * j));
    expected.push_back((-b - root) / (2.0 * j));
  }
  const Eigen::VectorXcd poles = Eigen::MatrixXd(rotor.a).eigenvalues();
  for (const auto& e : expected) {
    double best = 1e9;
    for (Eigen::Index i = 0; i < poles.size(); ++i) best = std::min(best, std::abs(poles(i) - e));
    EXPECT_LT(best, 1e-8 * std::abs(e)) << e;
  }
  // Ω = 0 gives back the paper's model exactly.
  const auto still = rt::model::build_rigid_rotor(p, 0.0);
  EXPECT_EQ((still.a.bottomRightCorner<4, 4>()).norm(), 0.0);
}

TEST(FullModel, GravityCurrentIsOnePointNineSevenAmps) {
  const MachineParameters p;
  const auto currents = rt::model::gravity_holding_currents(p);
  EXPECT_NEAR(currents.drive_end_a, 1.97, 0.005);
  EXPECT_NEAR(currents.non_drive_end_a, 1.97, 0.005);
  // The model agrees: with i_y = 1.97 A per end the rotor's acceleration balances −g.
  const auto model = rt::model::build_radial_model(p);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(12);
  x(1) = currents.drive_end_a;
  x(3) = currents.non_drive_end_a;
  const Eigen::VectorXd x_dot = model.continuous.a * x + model.continuous.b * x.head(4);  // steady current
  EXPECT_NEAR(x_dot(9), p.gravity_m_per_s2, 1e-9);   // ÿ_D
  EXPECT_NEAR(x_dot(11), p.gravity_m_per_s2, 1e-9);  // ÿ_ND
  EXPECT_NEAR(x_dot(8), 0.0, 1e-12);
}

TEST(FullModel, StructureOfEquationTen) {
  const MachineParameters p;
  const auto model = rt::model::build_radial_model(p);
  const auto& a = model.continuous.a;
  EXPECT_EQ(a.rows(), 12);
  EXPECT_DOUBLE_EQ(a(0, 0), -p.current_loop_bandwidth_rad_s);
  EXPECT_DOUBLE_EQ(model.continuous.b(3, 3), p.current_loop_bandwidth_rad_s);
  EXPECT_EQ(model.continuous.c.leftCols(4).norm(), 0.0);
  EXPECT_EQ(a.topRightCorner(4, 8).norm(), 0.0);
  // Current-loop poles −ω_bw (4) plus the rigid-body poles.
  const Eigen::VectorXcd poles = a.eigenvalues();
  int actuator = 0;
  for (Eigen::Index i = 0; i < poles.size(); ++i) {
    actuator += std::abs(poles(i) + p.current_loop_bandwidth_rad_s) < 1e-6 ? 1 : 0;
  }
  EXPECT_EQ(actuator, 4);
}

TEST(FullModel, InvalidParametersAreRejectedWithTheField) {
  MachineParameters p;
  p.mass_kg = -1.0;
  try {
    (void)rt::model::build_radial_model(p);
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("mass_kg = -1"), std::string::npos) << error.what();
  }
  EXPECT_THROW((void)rt::model::build_rigid_rotor(MachineParameters{}, std::nan("")), std::invalid_argument);
}

TEST(AxialModel, PointMassPoles) {
  rt::model::AxialBearingParameters axial;
  const auto ss = rt::model::build_axial_model(axial);
  const Eigen::VectorXcd poles = ss.a.eigenvalues();
  const double expected = std::sqrt(axial.position_stiffness_n_per_m / axial.mass_kg);
  EXPECT_NEAR(std::max(poles(0).real(), poles(1).real()), expected, 1e-9 * expected);
  EXPECT_NEAR(std::min(poles(0).real(), poles(1).real()), -expected, 1e-9 * expected);
  EXPECT_DOUBLE_EQ(ss.b(1, 0), axial.current_stiffness_n_per_a / axial.mass_kg);
  axial.current_stiffness_n_per_a = 0.0;
  EXPECT_THROW((void)rt::model::build_axial_model(axial), std::invalid_argument);
}

}  // namespace
