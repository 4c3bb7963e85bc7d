#pragma once
/// @file
/// Step VI policy: what one identification job measures, and how its refinement pass is chosen.
///
/// A job is the stepped-sine plan of the request (rt/excite, compiled for the machine's T_s) and,
/// with `refine_mode`, a second pass of kRefinePoints frequencies per input within
/// ±kRefineBandFraction of the first mode the sweep found (docs/ident.md). Until the sweep has found
/// it, the time left assumes the refinement near kRefineGuessFraction · f_max.
///
/// The excitation inputs and outputs have one name each at every boundary (API, stored run
/// config, messages): rt::excite::to_string / input_from_name, x_D, y_D, x_ND, y_ND (radial, D =
/// drive end) and z (axial).

#include <nlohmann/json.hpp>

#include "rt/excite/stepped_sine.hpp"

namespace server::app {

class IdentificationEta;

inline constexpr double kOrbitWindowS = 0.25;         ///< levitation orbit before the excitation (ISO 14839-2)
inline constexpr int kRefinePoints = 21;              ///< dense band of the refinement pass
inline constexpr double kRefineBandFraction = 0.08;   ///< ± around the coarse mode
inline constexpr double kRefineGuessFraction = 0.8;   ///< where the mode is assumed before the sweep finds it

struct IdentificationRequest {
  rt::excite::SteppedSinePlan plan;
  rt::excite::SteppedSineSchedule schedule;  ///< compiled for the machine's T_s
  bool refine_mode = false;                  ///< second pass around the first mode found
};

/// The refinement pass around `coarse_mode_hz`: the request's plan with kRefinePoints frequencies
/// in ±kRefineBandFraction instead of its grid.
rt::excite::SteppedSinePlan refinement_plan(const rt::excite::SteppedSinePlan& plan, double coarse_mode_hz);

/// Rig seconds the refinement pass is expected to take, judged from the sweep so far (`eta`), while
/// its frequencies are not known yet; 0 without refine_mode.
double refinement_rig_s_estimate(const IdentificationRequest& request, const IdentificationEta& eta);

/// The plan's inputs and settings as stored in the run's config (API names, docs/api.md).
nlohmann::json plan_json(const rt::excite::SteppedSinePlan& plan, bool refine_mode);

}  // namespace server::app
