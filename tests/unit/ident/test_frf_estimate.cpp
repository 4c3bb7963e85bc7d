// The indirect FRF estimate against closed forms: records built from a known plant G and known
// experiments (Y = G·U, U = S·D), for the stepped sine's four single-input experiments and for the
// multisine's orthogonal blocks (four, and eight by least squares).
#include <complex>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "rt/excite/multisine_plan.hpp"
#include "rt/ident/frf.hpp"

using namespace rt;
using Matrix4cd = ident::Matrix4cd;

namespace {

Matrix4cd known_plant() {
  Matrix4cd g;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) g(i, j) = std::complex<double>(i == j ? -3e-6 : 0.4e-6 * (i + 1), 0.7e-6 * (j - i));
  return g;
}

Matrix4cd known_sensitivity() {
  Matrix4cd s = Matrix4cd::Identity();
  s(0, 1) = {0.1, -0.2};
  s(2, 3) = {-0.05, 0.3};
  s(3, 0) = {0.2, 0.1};
  return s;
}

/// One record per experiment e: excitation D_e, U_e = S·D_e, Y_e = G·U_e.
std::vector<excite::PointRecord> records(const std::vector<Eigen::Vector4cd>& excitation, bool stepped_sine) {
  std::vector<excite::PointRecord> out;
  for (std::size_t e = 0; e < excitation.size(); ++e) {
    excite::PointRecord r;
    r.frequency_hz = 123.0;
    r.experiment = static_cast<std::uint8_t>(e);
    r.input = static_cast<excite::ExcitationInput>(e % 4);
    const Eigen::Vector4cd u = known_sensitivity() * excitation[e];
    const Eigen::Vector4cd y = known_plant() * u;
    for (int i = 0; i < 4; ++i) {
      r.lock_in.mean[excite::ch_x_d + i] = y(i);
      r.lock_in.mean[excite::ch_i_x_d + i] = u(i);
      r.lock_in.coherence[excite::ch_x_d + i] = 0.99;
      r.lock_in.variance[excite::ch_x_d + i] = 1e-18;
      if (!stepped_sine) r.excitation[i] = excitation[e](i);
    }
    r.lock_in.mean[excite::ch_excitation] = excitation[e](e % 4);
    r.lock_in.blocks = 4;
    out.push_back(r);
  }
  return out;
}

void expect_known(const ident::FrfEstimate& est) {
  ASSERT_EQ(est.radial.size(), 1u);
  const ident::FrfPoint& p = est.radial[0];
  EXPECT_LT((p.plant - known_plant()).norm() / known_plant().norm(), 1e-12);
  EXPECT_LT((p.input_sensitivity - known_sensitivity()).norm(), 1e-12);
  EXPECT_LT((p.process_sensitivity - known_plant() * known_sensitivity()).norm() / known_plant().norm(), 1e-12);
  EXPECT_NEAR(p.coherence(1, 2), 0.99, 1e-12);
}

}  // namespace

// Stepped sine: D diagonal (each experiment excites its own input), the excitation taken from the
// lock-in's excitation channel.
TEST(FrfEstimate, SteppedSineExperimentsGiveThePlantAndTheSensitivities) {
  std::vector<Eigen::Vector4cd> d;
  for (int e = 0; e < 4; ++e) {
    Eigen::Vector4cd v = Eigen::Vector4cd::Zero();
    v(e) = std::polar(0.1 + 0.05 * e, 0.3 * e);
    d.push_back(v);
  }
  expect_known(ident::estimate_frf(records(d, true)));
}

// Multisine: every input in every block with its line phase and the block's Hadamard sign.
TEST(FrfEstimate, OrthogonalBlocksGiveThePlantAlsoByLeastSquares) {
  for (int blocks : {4, 8}) {
    std::vector<Eigen::Vector4cd> d;
    for (int b = 0; b < blocks; ++b) {
      Eigen::Vector4cd v;
      for (int i = 0; i < 4; ++i) v(i) = static_cast<double>(excite::block_sign(i, b)) * std::polar(0.05, 0.9 * i + 0.2);
      d.push_back(v);
    }
    const ident::FrfEstimate est = ident::estimate_frf(records(d, false));
    expect_known(est);
    Eigen::MatrixXcd u(4, blocks);
    for (int b = 0; b < blocks; ++b) u.col(b) = known_sensitivity() * d[static_cast<std::size_t>(b)];
    const Eigen::VectorXd sv = u.jacobiSvd().singularValues();
    EXPECT_NEAR(est.radial[0].condition_u, sv(0) / sv(3), 1e-9 * sv(0) / sv(3)) << blocks;
    // the noise variance of the mean over the repeats: 1e-18 / (blocks / 4)
    EXPECT_NEAR(est.radial[0].noise_variance(0, 0), 1e-18 / (blocks / 4), 1e-30) << blocks;
  }
}

TEST(FrfEstimate, IncompleteFrequenciesAreLeftOut) {
  std::vector<excite::PointRecord> recs(3);
  for (int j = 0; j < 3; ++j) {
    recs[j].input = static_cast<excite::ExcitationInput>(j);
    recs[j].experiment = static_cast<std::uint8_t>(j);
    recs[j].frequency_hz = 100.0;
  }
  EXPECT_TRUE(ident::estimate_frf(recs).radial.empty());
}
