#include "server/app/identification_plan.hpp"

#include "rt/ident/mode_estimate.hpp"
#include "server/app/identification_eta.hpp"

namespace server::app {

using nlohmann::json;

rt::excite::SteppedSinePlan refinement_plan(const rt::excite::SteppedSinePlan& plan, double coarse_mode_hz) {
  rt::excite::SteppedSinePlan dense = plan;
  dense.extra_frequencies_hz = rt::ident::refinement_frequencies(coarse_mode_hz, kRefineBandFraction, kRefinePoints);
  dense.points = 1;
  dense.f_min_hz = dense.f_max_hz = dense.extra_frequencies_hz.front();
  return dense;
}

double refinement_rig_s_estimate(const IdentificationRequest& request, const IdentificationEta& eta) {
  if (!request.refine_mode) return 0.0;
  const double f_guess = kRefineGuessFraction * request.plan.f_max_hz;
  return kRefinePoints * request.schedule.input_count * eta.point_s_near(f_guess);
}

json plan_json(const rt::excite::SteppedSinePlan& p, bool refine_mode) {
  json inputs = json::array();
  for (auto in : p.inputs) inputs.push_back(rt::excite::to_string(in));
  return {{"inputs", inputs},
          {"f_min_hz", p.f_min_hz},
          {"f_max_hz", p.f_max_hz},
          {"points", p.points},
          {"extra_frequencies_hz", p.extra_frequencies_hz},
          {"target_displacement_m", p.target_displacement_m},
          {"initial_amplitude_a", p.initial_amplitude_a},
          {"min_amplitude_a", p.min_amplitude_a},
          {"max_amplitude_a", p.max_amplitude_a},
          {"current_amplitude_limit_a", p.current_amplitude_limit_a},
          {"displacement_limit_m", p.displacement_limit_m},
          {"current_limit_a", p.current_limit_a},
          {"envelope_guard", p.envelope_guard},
          {"blocks", p.blocks},
          {"settle_periods", p.settle_periods},
          {"max_relative_std", p.max_relative_std},
          {"max_measure_s", p.max_measure_s},
          {"refine_mode", refine_mode}};
}

}  // namespace server::app
