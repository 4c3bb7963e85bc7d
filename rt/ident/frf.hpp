#pragma once
/// @file
/// Plant FRF from closed-loop experiments, indirect method (off the cycle), for both excitation
/// methods: the stepped sine's four single-input experiments and the multisine's orthogonal blocks.
///
/// The excitation d is added to the controller output, so u = −K·y + d. For experiment j at frequency
/// ω the records give the first-harmonic vectors Y_j (4 sensors), U_j (4 current demands as sent) and
/// D_j (the excitation on the 4 inputs: the stepped sine's only on its own input, the multisine's on
/// all four with the block's signs). Stacking the E ≥ 4 experiments, Y = [Y₁…Y_E] etc.:
///
///     G(jω)   = Y·U⁻¹        (E = 4; least squares Y·Uᴴ(U·Uᴴ)⁻¹ for more)   plant, m/A; the controller cancels
///     S_i(jω) = U·D⁻¹                                                   input sensitivity (I + K G)⁻¹
///     PS(jω)  = Y·D⁻¹                                                   process sensitivity
///
/// (for the stepped sine D is diagonal: S_i column j = U_j/d_j).
/// Because Y and U are both correlated with the known d, noise fed back by the controller does not
/// bias G (unlike the direct estimate Y/U from spectra). G is the plant as the controller sees it:
/// from the demand computed in cycle n to the position read in cycle n, i.e. it includes the bus
/// latency and the loop's one-cycle staging.
///
/// Quality per element: coherence γ²_ij of sensor i in experiment j (block coherence of the lock-in,
/// or period coherence of the multisine), the noise variance of Y_ij from the block-to-block
/// (period-to-period) spread, and σ_|G|/|G| of each element of G by first-order propagation of the
/// noise variances of Y and U through G = Y·U⁺ (frf.cpp; it grows where an element is small
/// against its row), or the Bendat–Piersol √((1 − γ²)/(2·M·γ²)) where a record has one block. With
/// more than four experiments, column j summarises experiments j, j+4, …. The axial input gives
/// the SISO G_z = Z/I_z.

#include <array>
#include <complex>
#include <vector>

#include <Eigen/Core>

#include "rt/excite/stepped_sine.hpp"

namespace rt::ident {

using Matrix4cd = Eigen::Matrix<std::complex<double>, 4, 4>;

struct FrfPoint {
  double frequency_hz = 0.0;
  Matrix4cd plant = Matrix4cd::Zero();              ///< G (m/A)
  Matrix4cd input_sensitivity = Matrix4cd::Zero();  ///< S_i (A/A)
  Matrix4cd process_sensitivity = Matrix4cd::Zero();///< PS (m/A)
  Eigen::Matrix4d coherence = Eigen::Matrix4d::Zero();        ///< γ² (sensor i, experiment j)
  Eigen::Matrix4d relative_std = Eigen::Matrix4d::Zero();     ///< σ_|G_ij|/|G_ij| (see file comment)
  Eigen::Matrix4d noise_variance = Eigen::Matrix4d::Zero();   ///< σ² of Y (sensor i, experiment j), m²
  Eigen::Vector4d amplitude_a = Eigen::Vector4d::Zero();      ///< excitation amplitude per experiment
  double condition_u = 0.0;                         ///< cond([U₁…U₄]) (large = experiments not independent)
};

struct AxialFrfPoint {
  double frequency_hz = 0.0;
  std::complex<double> plant{0.0, 0.0};             ///< G_z (m/A)
  std::complex<double> input_sensitivity{0.0, 0.0};
  double coherence = 0.0;
  double amplitude_a = 0.0;
};

struct FrfEstimate {
  std::vector<FrfPoint> radial;       ///< frequencies where all four radial experiments finished
  std::vector<AxialFrfPoint> axial;   ///< frequencies of the axial experiment
};

/// Builds the estimate from published records (any order; records of one frequency are matched by
/// their frequency, one per experiment, the later one kept). A radial point needs four independent
/// experiments at that frequency (all four stepped-sine inputs, or four multisine blocks);
/// incomplete frequencies (e.g. after an abort) are left out.
FrfEstimate estimate_frf(const std::vector<excite::PointRecord>& records);

/// Copies the published records of a generator (safe while it runs: records [0, count) are final).
std::vector<excite::PointRecord> collect_records(const excite::SteppedSine& generator);

/// The excitation vector of a record (its `excitation`, or for a stepped-sine record without one the
/// lock-in's excitation coefficient on its own input).
std::array<std::complex<double>, 4> excitation_vector(const excite::PointRecord& record);

}  // namespace rt::ident
