#pragma once
/// @file
/// Plant FRF from closed-loop stepped-sine experiments, indirect method (off the cycle).
///
/// The excitation d is added to the controller output of input j, so u = −K·y + d. Lock-in against d
/// gives, for experiment j at frequency ω, the first-harmonic vectors Y_j (4 sensors) and U_j
/// (4 current demands as sent). Stacking the four experiments,
///
///     G(jω) = [Y₁ … Y₄] · [U₁ … U₄]⁻¹                  (plant, m/A; the controller cancels)
///     S_i(jω) = [U₁/D₁ … U₄/D₄]                          (input sensitivity (I + K G)⁻¹, column j)
///     PS(jω)  = [Y₁/D₁ … Y₄/D₄]                          (process sensitivity)
///
/// Because Y and U are both correlated with the known d, noise fed back by the controller does not
/// bias G (unlike the direct estimate Y/U from spectra). G is the plant as the controller sees it:
/// from the demand computed in cycle n to the position read in cycle n, i.e. it includes the bus
/// latency and the loop's one-cycle staging.
///
/// Quality per element: coherence γ²_ij of sensor i in experiment j (lock-in block coherence, see
/// rt/excite/lock_in.hpp) and the Bendat–Piersol relative standard deviation
/// σ_|G|/|G| ≈ √((1 − γ²)/(2·M·γ²)). The axial input gives the SISO G_z = Z/I_z.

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
  Eigen::Matrix4d relative_std = Eigen::Matrix4d::Zero();     ///< σ_|G|/|G| estimate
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
/// their coherent frequency). A radial point needs all four radial inputs at that frequency;
/// incomplete frequencies (e.g. after an abort) are left out.
FrfEstimate estimate_frf(const std::vector<excite::PointRecord>& records);

/// Copies the published records of a generator (safe while it runs: records [0, count) are final).
std::vector<excite::PointRecord> collect_records(const excite::SteppedSine& generator);

}  // namespace rt::ident
