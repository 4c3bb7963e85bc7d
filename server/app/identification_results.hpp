#pragma once
/// @file
/// Identification results as JSON, stored with the run and served by GET /api/runs/{id}/frf
/// (docs/api.md has the exact shapes), plus the CSV and .mat exports.
///
/// Storage: one db::FrfPoint row per coherent frequency of the run. Its `response` holds
///   {"records": [every finished excitation point at that frequency, live form],
///    "radial": {G, S_i, coherence, relative_std, condition_u, G_model, ... } | null,
///    "axial":  {G_z, S_z, coherence, ...} | null,
///    "matrix": "G" | "live_responses", "re": [[..]], "im": [[..]]}   (the store's common form)
/// With a radial estimate re/im/coherence are G and its γ² (4×4); otherwise (axial only, or a
/// frequency an abort left incomplete) the live responses Y_c/U_j, one column per finished point.
/// `snr_db` = 10·log10(γ²/(1−γ²)) of `coherence`.
/// The run-level evaluation (first mode, ISO 14839-3/-2) is in the run's metrics.
///
/// Live per point (ident_point): response_c = Y_c / U_j — the sensor's lock-in coefficient over the
/// lock-in of the excited input's current demand as sent. Complex numbers are [re, im].

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "db/records.hpp"
#include "rt/control/gain_set.hpp"
#include "rt/excite/multisine_analysis.hpp"
#include "rt/excite/stepped_sine.hpp"
#include "rt/ident/frf.hpp"
#include "rt/model/machine_parameters.hpp"

namespace server::app {

/// Peak |S_jj| per axis j (x_D, y_D, x_ND, y_ND) over a sensitivity sequence, with its frequency.
struct SensitivityPeaks {
  std::array<double, 4> peak{};
  std::array<double, 4> peak_hz{};
  double worst = 0.0;
};
SensitivityPeaks sensitivity_peaks(const std::vector<rt::ident::Matrix4cd>& sensitivity,
                                   const std::vector<double>& frequencies_hz);

/// SNR in dB from a coherence γ² (clamped to ±99 dB).
double snr_db_from_coherence(double coherence);

/// Live JSON of one finished point (ident_point without "op"/"run_id"); `index` = publication order.
nlohmann::json point_json(const rt::excite::PointRecord& record, std::size_t index);

/// 0-peak displacement per end (D, ND) about the position reference, m.
struct OrbitPeaks {
  double drive_end_m = 0.0;
  double non_drive_end_m = 0.0;
  bool measured = false;
};

struct IdentificationEvaluation {
  std::vector<db::FrfPoint> rows;  ///< to store (see file comment)
  nlohmann::json metrics;          ///< mode, iso14839_3, iso14839_2, counts
};

/// Estimates the FRF (indirect closed loop), model overlay (design model of `machine`,
/// `latency_cycles`), first mode, ISO 14839-3 (peak |S_i,jj| of `active_gains` on the measured G,
/// when given) and ISO 14839-2 (from `orbit`).
IdentificationEvaluation evaluate_identification(const std::vector<rt::excite::PointRecord>& records,
                                                 const rt::model::MachineParameters& machine, int latency_cycles,
                                                 const std::optional<rt::control::RadialGainSet>& active_gains,
                                                 const OrbitPeaks& orbit);

/// The `frf` object of GET /api/runs/{id}/frf from stored rows (null when no radial/axial estimate).
nlohmann::json frf_json_from_rows(const std::vector<db::FrfPoint>& rows);
/// Every stored point (live form), in frequency order then input order.
nlohmann::json points_from_rows(const std::vector<db::FrfPoint>& rows);

/// CSV: one row per (frequency, output, input) of the radial estimate (header in docs/api.md).
std::string frf_csv(const std::vector<db::FrfPoint>& rows);
/// Radial estimate back as rt FRF points plus the model overlay, for the .mat export.
void frf_points_from_rows(const std::vector<db::FrfPoint>& rows, std::vector<rt::ident::FrfPoint>& frf,
                          std::vector<rt::ident::Matrix4cd>& model);

/// The multisine's nonlinear distortion report: per output the levels at the unexcited odd and the
/// even lines against the response and the noise (dB), whether it shows, one summary line.
nlohmann::json distortion_json(const rt::excite::DistortionReport& report);

/// ISO 14839-2 evaluation of per-end 0-peak displacements (limits from C_min = backup clearance).
nlohmann::json iso14839_2_json(const OrbitPeaks& orbit, double min_clearance_m);

}  // namespace server::app
