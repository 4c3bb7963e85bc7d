#pragma once
/// The step VI flow of the tests and the method comparison (tests/bench/ident): a sweep, a dense
/// second pass around the mode the sweep found, the FRF, the fit with the mass held at the model's,
/// and the checks against the twin's own truth (its linearisation and parameters), which the code
/// under test never starts from.

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "rt/excite/multisine_plan.hpp"
#include "rt/excite/stepped_sine.hpp"
#include "rt/ident/flexible_model.hpp"
#include "rt/ident/frf.hpp"
#include "rt/ident/identification_run.hpp"
#include "rt/ident/mode_estimate.hpp"
#include "rt/ident/parameter_fit.hpp"
#include "tests/support/twin_rig.hpp"

namespace test_support {

struct FlowResult {
  rt::ident::ExcitationMethod method = rt::ident::ExcitationMethod::stepped_sine;
  bool finished = false;
  std::string detail;                          ///< why not finished
  std::vector<rt::excite::PointRecord> records;   ///< both passes
  double rig_time_s = 0.0, wall_time_s = 0.0;  ///< both passes
  double coarse_mode_hz = 0.0;
  rt::ident::FrfEstimate frf;
  double peak_current_a = 0.0;                 ///< over every excited cycle of both passes
  double peak_displacement_m = 0.0;
  std::optional<rt::excite::DistortionReport> distortion;   ///< multisine, sweep
};

inline rt::ident::IdentificationOutcome run_pass(TwinRig& rig, rt::ident::IdentificationSession& session) {
  return rt::ident::run_identification_virtual(*rig.loop, rig.clock, session);
}

inline rt::ident::IdentificationOutcome run_stepped_sine(TwinRig& rig, const rt::excite::SteppedSinePlan& plan) {
  rt::ident::SteppedSineSession session(rt::excite::compile_plan(plan, rig.machine.sample_time_s));
  return run_pass(rig, session);
}

inline rt::ident::IdentificationOutcome run_multisine(TwinRig& rig, const rt::excite::MultisinePlan& plan) {
  rt::ident::MultisineSession session(rt::excite::compile_multisine_plan(plan, rig.machine.sample_time_s));
  return run_pass(rig, session);
}

/// Sweep with `plan`, then the same plan reduced to 21 points within ±8 % of the coarse mode.
template <class Plan>
FlowResult identify_with_refinement(TwinRig& rig, const Plan& plan) {
  FlowResult out;
  const auto run = [&](const Plan& p) {
    if constexpr (std::is_same_v<Plan, rt::excite::MultisinePlan>) {
      out.method = rt::ident::ExcitationMethod::multisine;
      return run_multisine(rig, p);
    } else {
      out.method = rt::ident::ExcitationMethod::stepped_sine;
      return run_stepped_sine(rig, p);
    }
  };
  const auto add = [&](const rt::ident::IdentificationOutcome& o) {
    out.records.insert(out.records.end(), o.records.begin(), o.records.end());
    out.rig_time_s += o.rig_time_s;
    out.wall_time_s += o.wall_time_s;
    out.peak_current_a = std::max(out.peak_current_a, o.peak_current_a);
    out.peak_displacement_m = std::max(out.peak_displacement_m, o.peak_displacement_m);
    if (o.status != rt::excite::RunStatus::completed)
      out.detail = std::string(rt::excite::to_string(o.abort_reason)) + ": " + rt::excite::describe(o.abort_at, o.abort_reason) +
                   " " + o.stop_detail + o.error;
    return o.status == rt::excite::RunStatus::completed;
  };
  const auto sweep = run(plan);
  out.distortion = sweep.distortion;
  if (!add(sweep)) return out;
  const rt::ident::ModeEstimate coarse = rt::ident::estimate_first_mode(rt::ident::estimate_frf(out.records).radial);
  out.coarse_mode_hz = coarse.coarse_frequency_hz;
  if (!(coarse.coarse_frequency_hz > 0.0)) {
    out.detail = "no coarse mode: " + coarse.note;
    return out;
  }
  Plan dense = plan;
  dense.extra_frequencies_hz = rt::ident::refinement_frequencies(coarse.coarse_frequency_hz, 0.08, 21);
  dense.points = 1;   // the grid is the dense band alone
  dense.f_min_hz = dense.f_max_hz = dense.extra_frequencies_hz.front();
  if (!add(run(dense))) return out;
  out.frf = rt::ident::estimate_frf(out.records);
  out.finished = true;
  return out;
}

/// An element-point whose own σ_|G|/|G| is at most this claims better than 1 dB / 5° at 3σ.
inline constexpr double kConfidentSigma = 0.025;

struct FrfError {
  double worst_db = 0.0, worst_deg = 0.0;
  double worst_db_hz = 0.0, worst_deg_hz = 0.0;
  int worst_deg_element[2] = {0, 0};
  double worst_deg_coherence = 0.0, worst_deg_relative_size = 0.0;   ///< γ² and |G_ij| / its row's largest there
  int element_points = 0;   ///< diagonal + significant cross terms compared
  /// Over the confident element-points only: the estimate's own σ_|G|/|G| at most kConfidentSigma.
  double worst_db_confident = 0.0, worst_deg_confident = 0.0;
  int unconfident_points = 0;
  /// Element-points outside 1 dB / 5° and also outside three of the estimate's own σ (relative_std):
  /// where the FRF is wrong without saying so.
  int unflagged_outliers = 0;
};

/// Measured G against the twin's linearisation times the loop's one-cycle staging (SimBus latency 1),
/// over [low, high], at every element at least 0.1 × the largest of its row at that frequency: that
/// is the diagonal except in its notches (between the rigid body and the mode a diagonal element can
/// fall to 1/20 of the cross term in its row, where any estimate's relative error is that ratio
/// times the row's), and the cross terms where they matter.
inline FrfError frf_error(const rt::ident::FrfEstimate& est, const rt::twin::DigitalTwin& twin, double low_hz = 10.0,
                          double high_hz = 750.0, double ts = 50e-6) {
  FrfError e;
  std::vector<double> f;
  for (const auto& p : est.radial) f.push_back(p.frequency_hz);
  const auto lin = twin.linearised_plant_frf(f);
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (f[k] < low_hz || f[k] > high_hz) continue;
    const rt::ident::Matrix4cd t = lin[k] * std::polar(1.0, -2.0 * std::numbers::pi * f[k] * ts);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        if (std::abs(t(i, j)) < 0.1 * t.row(i).cwiseAbs().maxCoeff()) continue;
        ++e.element_points;
        const std::complex<double> ratio = est.radial[k].plant(i, j) / t(i, j);
        const double d_db = std::abs(20.0 * std::log10(std::abs(ratio)));
        const double d_deg = std::abs(std::arg(ratio)) * 180.0 / std::numbers::pi;
        const double sigma = est.radial[k].relative_std(i, j);
        if (sigma <= kConfidentSigma) {
          e.worst_db_confident = std::max(e.worst_db_confident, d_db);
          e.worst_deg_confident = std::max(e.worst_deg_confident, d_deg);
        } else {
          ++e.unconfident_points;
        }
        const double three_sigma_db = 20.0 * std::log10(1.0 + 3.0 * sigma), three_sigma_deg = 3.0 * sigma * 180.0 / std::numbers::pi;
        if ((d_db > 1.0 && d_db > three_sigma_db) || (d_deg > 5.0 && d_deg > three_sigma_deg)) ++e.unflagged_outliers;
        if (d_db > e.worst_db) { e.worst_db = d_db; e.worst_db_hz = f[k]; }
        if (d_deg > e.worst_deg) {
          e.worst_deg = d_deg;
          e.worst_deg_hz = f[k];
          e.worst_deg_element[0] = i;
          e.worst_deg_element[1] = j;
          e.worst_deg_coherence = est.radial[k].coherence(i, j);
          e.worst_deg_relative_size = std::abs(t(i, j)) / t.row(i).cwiseAbs().maxCoeff();
        }
      }
  }
  return e;
}

struct FitErrors {
  rt::ident::ModeEstimate mode;
  rt::ident::FitResult fit;
  /// (fitted − true)/true: K_x D, ND, K_i D, ND, bending frequency, damping ratio
  double kx[2] = {0, 0}, ki[2] = {0, 0}, frequency = 0.0, damping = 0.0;
  double worst_k() const { return std::max({std::abs(kx[0]), std::abs(kx[1]), std::abs(ki[0]), std::abs(ki[1])}); }
};

/// The retune's fit (server: identification_retune): start from the model with the mode estimate,
/// mass, inertia and geometry held at the model's.
inline FitErrors fit_errors(const rt::ident::FrfEstimate& est, const rt::model::MachineParameters& machine,
                            const rt::twin::RigSimParameters& truth) {
  FitErrors e;
  e.mode = rt::ident::estimate_first_mode(est.radial);
  rt::ident::FlexibleModelParameters start = rt::ident::flexible_parameters_from_machine(machine, 1);
  if (e.mode.found) {
    start.bending_frequency_hz = e.mode.frequency_hz;
    start.bending_damping_ratio = std::clamp(e.mode.damping_ratio, 1e-3, 0.1);
  }
  e.fit = rt::ident::fit_model(est.radial, start);
  const auto& m = e.fit.model;
  const auto rel = [](double fitted, double true_value) { return (fitted - true_value) / true_value; };
  e.kx[0] = rel(m.position_stiffness_n_per_m[0], truth.bearing_d.position_stiffness_n_per_m);
  e.kx[1] = rel(m.position_stiffness_n_per_m[1], truth.bearing_nd.position_stiffness_n_per_m);
  e.ki[0] = rel(m.current_stiffness_n_per_a[0], truth.bearing_d.current_stiffness_n_per_a);
  e.ki[1] = rel(m.current_stiffness_n_per_a[1], truth.bearing_nd.current_stiffness_n_per_a);
  e.frequency = rel(m.bending_frequency_hz, truth.bending.frequency_hz);
  e.damping = rel(m.bending_damping_ratio, truth.bending.damping_ratio);
  return e;
}

}  // namespace test_support
