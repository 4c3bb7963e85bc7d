#pragma once
/// @file
/// Model update: fit K_x and K_i per bearing, the bending mode's frequency, damping and shape, and
/// the current-loop bandwidth to the identified plant FRF (off the cycle).
///
/// Residual per used element (i, j) and frequency f_k in [band_low_hz, band_high_hz]:
///     r = w_ijk · (ln G_model − ln G_meas)   (complex log: real part = log-magnitude ratio,
///                                            imaginary part = phase difference, wrapped to (−π, π])
/// with w = 1/(σ_rel + floor), σ_rel the Bendat–Piersol estimate of the point. Used elements: the
/// diagonal plus every element whose median |G_ij| is at least `significance` × the median of its
/// row's diagonal ("significant cross terms"; at standstill the x–x and y–y couplings between the
/// ends).
/// Parameters θ: ln K_x,D, ln K_x,ND, ln K_i,D, ln K_i,ND, ln f_f, ln ζ, φ_a,D, φ_a,ND, φ_c,D, φ_c,ND,
/// ln ω_bw, τ_drive (extra drive dead time, scaled by 1e5). Mass, inertia, geometry and T_s are taken as known (they separate K_x from K_i: at low
/// frequency G → −K_i/K_x, above the rigid poles G → K_i/(m ω²)).
/// The split of the modal gain between the actuator shape φ_a and the sensor shape φ_c is not
/// identifiable from G (only φ_c,i·φ_a,j is, apart from the weak K_x·φ_a² stiffening), so a gauge
/// residual pulls φ_a,D, φ_a,ND towards the initial guess with weight `shape_gauge_weight`; report
/// the products (`modal_gain`) as the identified shape.
/// Solver: Levenberg–Marquardt with a forward-difference Jacobian (Nielsen damping update).

#include <array>
#include <string>
#include <vector>

#include "rt/ident/flexible_model.hpp"
#include "rt/ident/frf.hpp"

namespace rt::ident {

struct FitOptions {
  double band_low_hz = 10.0;
  double band_high_hz = 750.0;
  double significance = 0.1;
  double weight_floor = 0.01;
  double shape_gauge_weight = 0.3;
  int max_iterations = 60;
  double tolerance = 1e-9;          ///< relative cost decrease to stop
  bool fit_actuator_bandwidth = true;  ///< fit ω_bw and the drive dead time (else keep the initial ones)
};

struct FitResult {
  FlexibleModelParameters model;    ///< updated
  FlexibleModelParameters initial;
  double initial_rms = 0.0;         ///< RMS of the weighted residual before …
  double final_rms = 0.0;           ///< … and after the fit
  double rms_log_error = 0.0;       ///< unweighted RMS |ln G_model − ln G_meas| over used points (≈ dB/8.69 and rad)
  double max_magnitude_error_db = 0.0;
  double max_phase_error_deg = 0.0;
  int iterations = 0;
  bool converged = false;
  std::vector<std::array<int, 2>> elements;   ///< (i, j) used
  int points = 0;                             ///< frequencies used
  Eigen::Matrix4d modal_gain = Eigen::Matrix4d::Zero();  ///< φ_c,i · K_i,j · φ_a,j (per plane, identifiable)
  std::string note;
};

/// Throws std::invalid_argument naming the option on bad options or when no FRF point lies in band.
FitResult fit_model(const std::vector<FrfPoint>& frf, const FlexibleModelParameters& initial, const FitOptions& options = {});

}  // namespace rt::ident
