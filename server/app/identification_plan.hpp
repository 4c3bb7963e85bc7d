#pragma once
/// @file
/// Step VI policy: what one identification job measures, and how its refinement pass is chosen.
///
/// A job is the request's plan of its method — the multisine (the default, docs/ident.md "Which
/// method") or the stepped sine, compiled for the machine's T_s (rt/excite) — and, with
/// `refine_mode`, a second pass of the same method with kRefinePoints frequencies within
/// ±kRefineBandFraction of the first mode the sweep found. Until the sweep has found it, the time left
/// assumes the stepped sine's refinement near kRefineGuessFraction · f_max; the multisine's passes
/// last as long whatever their lines.
///
/// The excitation inputs and outputs have one name each at every boundary (API, stored run
/// config, messages): rt::excite::to_string / input_from_name, x_D, y_D, x_ND, y_ND (radial, D =
/// drive end) and z (axial).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rt/excite/multisine_plan.hpp"
#include "rt/excite/stepped_sine.hpp"
#include "rt/ident/excitation_session.hpp"

namespace server::app {

class IdentificationEta;

inline constexpr double kOrbitWindowS = 0.25;         ///< levitation orbit before the excitation (ISO 14839-2)
inline constexpr int kRefinePoints = 21;              ///< dense band of the refinement pass
inline constexpr double kRefineBandFraction = 0.08;   ///< ± around the coarse mode
inline constexpr double kRefineGuessFraction = 0.8;   ///< where the mode is assumed before the sweep finds it

struct IdentificationRequest {
  rt::ident::ExcitationMethod method = rt::ident::ExcitationMethod::multisine;
  rt::excite::SteppedSinePlan plan;                  ///< method stepped_sine
  rt::excite::SteppedSineSchedule schedule;          ///< compiled for the machine's T_s
  rt::excite::MultisinePlan multisine;               ///< method multisine
  rt::excite::MultisineSchedule multisine_schedule;  ///< compiled for the machine's T_s
  bool refine_mode = false;                          ///< second pass around the first mode found
};

/// The excitation in progress: the stepped sine's point (input, frequency) or the multisine's block.
struct PointInProgress {
  rt::excite::ExcitationInput input = rt::excite::ExcitationInput::x_d;
  double frequency_hz = 0.0;
  int block = -1;    ///< multisine: orthogonal block being measured (−1: a stepped-sine point)
  int blocks = 0;    ///< multisine: blocks of the pass
};

/// One pass of a job (the sweep or the refinement), either method.
struct IdentificationPass {
  rt::ident::ExcitationMethod method = rt::ident::ExcitationMethod::multisine;
  rt::excite::SteppedSineSchedule stepped;
  rt::excite::MultisineSchedule multisine;

  std::uint32_t records_planned() const;
  /// The session that plays it on the loop (off the cycle: the multisine's tables and recording).
  std::unique_ptr<rt::ident::IdentificationSession> session() const;
  /// What is being measured once `records_published` records are out; none when all are.
  std::optional<PointInProgress> current(std::uint32_t records_published) const;
  /// The inputs it excites and its frequency grid.
  std::vector<rt::excite::ExcitationInput> inputs() const;
  std::vector<double> frequencies_hz() const;
};

/// The request's first pass.
IdentificationPass sweep_pass(const IdentificationRequest& request);
/// The refinement pass around `coarse_mode_hz` (the request's method and settings, dense band).
IdentificationPass refinement_pass(const IdentificationRequest& request, double coarse_mode_hz, double sample_time_s);

/// The refinement pass around `coarse_mode_hz`: the request's plan with kRefinePoints frequencies
/// in ±kRefineBandFraction instead of its grid.
rt::excite::SteppedSinePlan refinement_plan(const rt::excite::SteppedSinePlan& plan, double coarse_mode_hz);

/// Rig seconds the refinement pass is expected to take, judged from the sweep so far (`eta`), while
/// its frequencies are not known yet; 0 without refine_mode.
double refinement_rig_s_estimate(const IdentificationRequest& request, const IdentificationEta& eta);

/// The request's method, inputs and settings as stored in the run's config (API names, docs/api.md).
nlohmann::json plan_json(const IdentificationRequest& request);

}  // namespace server::app
