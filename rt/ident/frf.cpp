#include "rt/ident/frf.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/LU>
#include <Eigen/SVD>

namespace rt::ident {

using excite::ExcitationInput;
using excite::PointRecord;

std::vector<PointRecord> collect_records(const excite::SteppedSine& generator) {
  const std::uint32_t n = generator.records_published();
  std::vector<PointRecord> out;
  out.reserve(n);
  for (std::uint32_t i = 0; i < n; ++i) out.push_back(generator.record(i));
  return out;
}

std::array<std::complex<double>, 4> excitation_vector(const PointRecord& r) {
  std::array<std::complex<double>, 4> d = r.excitation;
  const bool empty = std::all_of(d.begin(), d.end(), [](const std::complex<double>& v) { return v == 0.0; });
  if (empty && r.input != ExcitationInput::axial) d[static_cast<int>(r.input)] = r.lock_in.mean[excite::ch_excitation];
  return d;
}

namespace {
// Coherent frequencies are exact rationals P/(N·T_s); key them with a relative tolerance.
long long frequency_key(double f) { return std::llround(f * 1e6); }

using Experiments = std::map<int, const PointRecord*>;  // experiment → record (the later one)

bool is_diagonal(const Eigen::MatrixXcd& d) {
  for (Eigen::Index i = 0; i < d.rows(); ++i)
    for (Eigen::Index j = 0; j < d.cols(); ++j)
      if (i != j && d(i, j) != 0.0) return false;
  return true;
}

/// X·D⁻¹ for the stepped sine's diagonal D (column by column, exactly U_j/d_j), else X·D⁺.
Matrix4cd right_divide(const Eigen::MatrixXcd& x, const Eigen::MatrixXcd& d) {
  if (d.cols() == 4 && is_diagonal(d)) {
    Matrix4cd out;
    for (int j = 0; j < 4; ++j) out.col(j) = x.col(j) / d(j, j);
    return out;
  }
  if (d.cols() == 4) {
    const Matrix4cd d4 = d;
    return x * d4.inverse();
  }
  return x * d.adjoint() * (d * d.adjoint()).inverse();
}

bool radial_point(const Experiments& experiments, FrfPoint& p) {
  const auto e = static_cast<Eigen::Index>(experiments.size());
  if (e < 4) return false;
  Eigen::MatrixXcd y(4, e), u(4, e), d(4, e);
  std::vector<const PointRecord*> recs;
  for (const auto& [id, r] : experiments) {
    (void)id;
    const Eigen::Index j = static_cast<Eigen::Index>(recs.size());
    const auto dv = excitation_vector(*r);
    for (int i = 0; i < 4; ++i) {
      y(i, j) = r->lock_in.mean[excite::ch_x_d + i];
      u(i, j) = r->lock_in.mean[excite::ch_i_x_d + i];
      d(i, j) = dv[i];
    }
    recs.push_back(r);
  }
  Eigen::JacobiSVD<Eigen::MatrixXcd> svd(u);
  const auto sv = svd.singularValues();
  p.condition_u = sv(3) > 0.0 ? sv(0) / sv(3) : INFINITY;
  if (!std::isfinite(p.condition_u)) return false;
  p.frequency_hz = recs.front()->frequency_hz;
  if (e == 4) {
    const Matrix4cd y4 = y, u4 = u;  // fixed size: the closed-form 4×4 inverse
    p.plant = y4 * u4.inverse();
  } else {
    p.plant = y * u.adjoint() * (u * u.adjoint()).inverse();
  }
  p.input_sensitivity = right_divide(u, d);
  p.process_sensitivity = right_divide(y, d);
  // σ of each element by first-order propagation of the records' noise variances (δG = (δY − G·δU)·U⁺,
  // the noise of the channels taken as independent): var G_ij = Σ_e |U⁺_ej|²·(σ²_Y,ie + Σ_m |G_im|²·σ²_U,me).
  // Unlike the single-channel coherence it grows where an element is small against its row (a notch
  // of the diagonal between the rigid body and the mode). Without a spread (one block) the
  // Bendat–Piersol form of the coherence stands in.
  const Eigen::MatrixXcd u_plus = e == 4 ? Eigen::MatrixXcd(Matrix4cd(u).inverse()) : Eigen::MatrixXcd(u.adjoint() * (u * u.adjoint()).inverse());
  Eigen::Matrix4d propagated = Eigen::Matrix4d::Zero();
  bool spread = true;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (Eigen::Index k = 0; k < e; ++k) {
        const excite::LockInResult& li = recs[static_cast<std::size_t>(k)]->lock_in;
        double v = li.variance[excite::ch_x_d + i];
        for (int m = 0; m < 4; ++m) v += std::norm(p.plant(i, m)) * li.variance[excite::ch_i_x_d + m];
        propagated(i, j) += std::norm(u_plus(k, j)) * v;
        spread = spread && li.blocks > 1;
      }
  // Column j: experiments j, j+4, … (one for the stepped sine).
  for (int j = 0; j < 4; ++j) {
    double blocks = 0.0;
    int count = 0;
    for (std::size_t k = static_cast<std::size_t>(j); k < recs.size(); k += 4, ++count) {
      const excite::LockInResult& li = recs[k]->lock_in;
      blocks += std::max<double>(1.0, li.blocks);
      for (int i = 0; i < 4; ++i) {
        p.coherence(i, j) += std::clamp(li.coherence[excite::ch_x_d + i], 1e-12, 1.0);
        p.noise_variance(i, j) += li.variance[excite::ch_x_d + i];
      }
    }
    for (int i = 0; i < 4; ++i) {
      p.coherence(i, j) /= count;
      p.noise_variance(i, j) /= static_cast<double>(count) * count;  // variance of the mean over the repeats
      const double g2 = p.coherence(i, j);
      p.relative_std(i, j) = spread && std::abs(p.plant(i, j)) > 0.0 ? std::sqrt(propagated(i, j)) / std::abs(p.plant(i, j))
                                                                       : std::sqrt((1.0 - g2) / (2.0 * blocks * g2));
    }
    p.amplitude_a(j) = recs[static_cast<std::size_t>(j)]->amplitude_a;
  }
  return true;
}

}  // namespace

FrfEstimate estimate_frf(const std::vector<PointRecord>& records) {
  FrfEstimate est;
  std::map<long long, Experiments> radial;
  std::map<long long, const PointRecord*> axial;
  for (const PointRecord& r : records) {
    if (r.input == ExcitationInput::axial)
      axial[frequency_key(r.frequency_hz)] = &r;  // a repeated frequency keeps the later record
    else
      radial[frequency_key(r.frequency_hz)][r.experiment] = &r;
  }
  for (const auto& [key, experiments] : radial) {
    (void)key;
    FrfPoint p;
    if (radial_point(experiments, p)) est.radial.push_back(p);
  }
  for (const auto& [key, a] : axial) {
    (void)key;
    AxialFrfPoint p;
    p.frequency_hz = a->frequency_hz;
    const auto& li = a->lock_in;
    p.plant = li.mean[excite::ch_z] / li.mean[excite::ch_i_z];
    p.input_sensitivity = li.mean[excite::ch_i_z] / li.mean[excite::ch_excitation];
    p.coherence = li.coherence[excite::ch_z];
    p.amplitude_a = a->amplitude_a;
    est.axial.push_back(p);
  }
  return est;
}

}  // namespace rt::ident
