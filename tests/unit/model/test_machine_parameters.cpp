#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "rt/model/machine_parameters.hpp"

namespace {

using rt::model::MachineParameters;

bool has_issue(const std::vector<rt::model::ParameterIssue>& issues, const std::string& field) {
  for (const auto& issue : issues) {
    if (issue.field == field) return true;
  }
  return false;
}

TEST(MachineParameters, Table1DefaultsAreValid) {
  EXPECT_TRUE(rt::model::validate_machine_parameters(MachineParameters{}).empty())
      << rt::model::describe_issues(rt::model::validate_machine_parameters(MachineParameters{}));
}

TEST(MachineParameters, EveryBadFieldIsNamedWithItsValue) {
  MachineParameters p;
  p.mass_kg = 0.0;
  p.axial.current_stiffness_n_per_a = -3.0;
  p.sample_time_s = std::numeric_limits<double>::quiet_NaN();
  p.bryson.max_input_a = -2.0;
  const auto issues = rt::model::validate_machine_parameters(p);
  EXPECT_TRUE(has_issue(issues, "mass_kg"));
  EXPECT_TRUE(has_issue(issues, "axial.current_stiffness_n_per_a"));
  EXPECT_TRUE(has_issue(issues, "sample_time_s"));
  EXPECT_TRUE(has_issue(issues, "bryson.max_input_a"));
  const std::string text = rt::model::describe_issues(issues);
  EXPECT_NE(text.find("axial.current_stiffness_n_per_a = -3"), std::string::npos) << text;
}

TEST(MachineParameters, SampleTimeIsBoundedSoAStepIvSimulationStaysBounded) {
  // 5 s of step IV at the lower bound is 5e5 loop cycles; below it the same request would run for
  // minutes on the one job worker (1e-7 s: 5e7 cycles).
  MachineParameters p;
  p.sample_time_s = 1e-5;
  EXPECT_FALSE(has_issue(rt::model::validate_machine_parameters(p), "sample_time_s"));
  p.sample_time_s = 9.9e-6;
  EXPECT_TRUE(has_issue(rt::model::validate_machine_parameters(p), "sample_time_s"));
  p.sample_time_s = 1e-7;
  EXPECT_TRUE(has_issue(rt::model::validate_machine_parameters(p), "sample_time_s"));
}

TEST(MachineParameters, UnitMistakesAndInconsistenciesAreCaught) {
  MachineParameters p;
  p.position_stiffness_n_per_m = 672e9;  // N/mm typed as N/µm
  EXPECT_TRUE(has_issue(rt::model::validate_machine_parameters(p), "position_stiffness_n_per_m"));
  p = MachineParameters{};
  p.backup_clearance_m = 0.7e-3;  // beyond the 0.6 mm air gap
  EXPECT_TRUE(has_issue(rt::model::validate_machine_parameters(p), "backup_clearance_m"));
  p = MachineParameters{};
  p.drive_current_limit_a = 1.5;  // below the 1.97 A gravity current
  EXPECT_TRUE(has_issue(rt::model::validate_machine_parameters(p), "drive_current_limit_a"));
  p = MachineParameters{};
  p.current_loop_bandwidth_rad_s = 1e5;  // faster than 1/T_s
  EXPECT_TRUE(has_issue(rt::model::validate_machine_parameters(p), "current_loop_bandwidth_rad_s"));
  p = MachineParameters{};
  p.c_m = p.a_m;  // sensor in the bearing plane
  EXPECT_TRUE(has_issue(rt::model::validate_machine_parameters(p), "c_m"));
}

TEST(MachineParameters, GravityCurrentsFollowTheLeverRule) {
  MachineParameters p;
  p.a_m = 0.1;
  p.b_m = 0.3;
  const auto i = rt::model::gravity_holding_currents(p);
  const double weight = p.mass_kg * p.gravity_m_per_s2;
  EXPECT_NEAR(i.drive_end_a * p.current_stiffness_n_per_a, 0.75 * weight, 1e-12);
  EXPECT_NEAR(i.non_drive_end_a * p.current_stiffness_n_per_a, 0.25 * weight, 1e-12);
}

}  // namespace
