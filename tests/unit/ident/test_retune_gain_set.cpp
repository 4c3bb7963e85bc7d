// The retune's gain set follows the gain-set convention of rt/control/gain_set.hpp: its leading 12
// states are the rigid model (10)'s [i; q_b; q̇_b], so that the loop's bumpless switch from the rigid
// design a rotor is lifted with carries physical states. Checked against the rigid model of rt/model,
// built independently of the flexible model: with the mode shapes zero the flexible model's leading
// block is that model exactly.
#include <gtest/gtest.h>

#include "rt/ident/flexible_model.hpp"
#include "rt/ident/retune.hpp"
#include "rt/model/discretisation.hpp"
#include "rt/model/radial_model.hpp"

using namespace rt;

TEST(RetuneGainSet, LeadingStatesAreTheRigidModels) {
  const model::MachineParameters machine;
  ident::FlexibleModelParameters p = ident::flexible_parameters_from_machine(machine, 1);
  p.shape_bearing = {0.0, 0.0};
  p.shape_sensor = {0.0, 0.0};
  const ident::RetuneResult r = ident::retune_lqr(p);
  ASSERT_TRUE(r.stable);
  const model::RadialModel rigid = model::build_radial_model(machine);
  const model::DiscreteStateSpace d = model::discretise_zoh(rigid.continuous, machine.sample_time_s);
  ASSERT_EQ(r.gains.n_states, 16);
  const Eigen::MatrixXd phi = r.gains.phi, gamma = r.gains.gamma, c = r.gains.c;
  EXPECT_LT((phi.topLeftCorner(12, 12) - d.phi).norm(), 1e-9 * d.phi.norm());
  EXPECT_LT((gamma.topRows(12) - d.gamma).norm(), 1e-9 * d.gamma.norm());
  EXPECT_LT((c.leftCols(12) - d.c).norm(), 1e-9 * d.c.norm());
  // without a mode shape the modal states neither drive nor see the rigid ones
  EXPECT_LT(phi.block(0, 12, 12, 4).norm(), 1e-12);
  EXPECT_LT(c.rightCols(4).norm(), 1e-12);
}

// With the mode in the model the leading block still means the same physical states: the output
// map of a rigid-body displacement (η = 0) is the rigid model's T_s·T_b⁻¹.
TEST(RetuneGainSet, RigidBodyOutputMapIsKeptWithTheMode) {
  const model::MachineParameters machine;
  const ident::RetuneResult r = ident::retune_lqr(ident::flexible_parameters_from_machine(machine, 1));
  const model::RadialModel rigid = model::build_radial_model(machine);
  const Eigen::MatrixXd c = r.gains.c;
  EXPECT_LT((c.leftCols(12) - rigid.continuous.c).norm(), 1e-9 * rigid.continuous.c.norm());
  EXPECT_GT(c.rightCols(4).norm(), 0.0);   // the sensors see the mode
}
