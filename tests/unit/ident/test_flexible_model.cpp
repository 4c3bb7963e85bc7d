#include <cmath>
#include <complex>
#include <numbers>

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cstdio>

#include "rt/ident/flexible_model.hpp"

using namespace rt;

// With zero mode shapes the flexible model is the rigid design model (10) of rt/model exactly.
TEST(FlexibleModel, ReducesToTheDesignModelWithoutTheMode) {
  model::MachineParameters m;
  auto p = ident::flexible_parameters_from_machine(m, 1);
  p.shape_bearing = {0.0, 0.0};
  p.shape_sensor = {0.0, 0.0};
  const std::vector<double> f{1.0, 10.0, 55.0, 300.0, 750.0};
  const auto a = ident::flexible_frf(p, f);
  const auto b = ident::design_model_frf(m, 1, f);
  for (std::size_t k = 0; k < f.size(); ++k)
    EXPECT_LT((a[k] - b[k]).norm() / b[k].norm(), 1e-9) << f[k];
}

// Open-loop poles: rigid ±√(2K_x/m) (cylindrical) and the bending pair near ω_f (closed forms).
TEST(FlexibleModel, PolesMatchClosedForms) {
  model::MachineParameters m;
  auto p = ident::flexible_parameters_from_machine(m, 1);
  p.shape_bearing = {0.0, 0.0};
  const auto c = ident::build_flexible_continuous(p);
  const Eigen::VectorXcd ev = c.a.eigenvalues();
  const double cyl = std::sqrt(2 * 672e3 / 11.65);
  bool found_cyl = false, found_mode = false;
  const double wf = 2 * std::numbers::pi * 600.0;
  for (int i = 0; i < ev.size(); ++i) {
    if (std::abs(ev(i) - std::complex<double>(cyl, 0)) < 1e-6 * cyl) found_cyl = true;
    if (std::abs(std::abs(ev(i)) - wf) < 1e-9 * wf && ev(i).imag() > 0) {
      found_mode = true;
      EXPECT_NEAR(-ev(i).real() / wf, 0.007, 1e-9);
    }
  }
  EXPECT_TRUE(found_cyl);
  EXPECT_TRUE(found_mode);
}

TEST(FlexibleModel, DelayStatesAreAPureDelay) {
  model::MachineParameters m;
  auto p = ident::flexible_parameters_from_machine(m, 2);
  const auto d = ident::build_flexible_discrete(p);
  EXPECT_EQ(d.phi.rows(), ident::kFlexibleStates + 8);
  const std::vector<double> f{30.0, 600.0};
  const auto a = ident::discrete_frf(d, 0, f);
  const auto b = ident::flexible_frf(p, f);
  for (std::size_t k = 0; k < f.size(); ++k) EXPECT_LT((a[k] - b[k]).norm() / b[k].norm(), 1e-9);
}

TEST(FlexibleModel, BadValuesNameTheField) {
  model::MachineParameters m;
  auto p = ident::flexible_parameters_from_machine(m, 1);
  p.current_stiffness_n_per_a[1] = -1.0;
  try {
    (void)ident::build_flexible_continuous(p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("current_stiffness_n_per_a[ND]"), std::string::npos);
  }
}
