#include "server/app/identification_plan.hpp"

#include <algorithm>

#include "rt/ident/mode_estimate.hpp"
#include "server/app/identification_eta.hpp"

namespace server::app {

using rt::excite::ExcitationInput;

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
  // The multisine's refinement lasts as long as its sweep (the same periods, blocks and shaping).
  if (request.method == rt::ident::ExcitationMethod::multisine) return request.multisine_schedule.nominal_duration_s() * eta.ratio();
  const double f_guess = kRefineGuessFraction * request.plan.f_max_hz;
  return kRefinePoints * request.schedule.input_count * eta.point_s_near(f_guess);
}

std::uint32_t IdentificationPass::records_planned() const {
  if (method == rt::ident::ExcitationMethod::multisine) return static_cast<std::uint32_t>(multisine.records_planned());
  return static_cast<std::uint32_t>(stepped.point_count * stepped.input_count);
}

std::unique_ptr<rt::ident::IdentificationSession> IdentificationPass::session() const {
  if (method == rt::ident::ExcitationMethod::multisine) return std::make_unique<rt::ident::MultisineSession>(multisine);
  return std::make_unique<rt::ident::SteppedSineSession>(stepped);
}

std::optional<PointInProgress> IdentificationPass::current(std::uint32_t published) const {
  if (published >= records_planned()) return std::nullopt;
  if (method == rt::ident::ExcitationMethod::multisine) {
    const int block = static_cast<int>(published) / std::max(1, multisine.line_count());
    return PointInProgress{static_cast<ExcitationInput>(block % rt::excite::kRadialInputCount), 0.0, block, multisine.blocks};
  }
  return PointInProgress{stepped.inputs[published / stepped.point_count], stepped.points[published % stepped.point_count].frequency_hz};
}

std::vector<ExcitationInput> IdentificationPass::inputs() const {
  if (method == rt::ident::ExcitationMethod::multisine)
    return {ExcitationInput::x_d, ExcitationInput::y_d, ExcitationInput::x_nd, ExcitationInput::y_nd};
  return {stepped.inputs.begin(), stepped.inputs.begin() + stepped.input_count};
}

std::vector<double> IdentificationPass::frequencies_hz() const {
  std::vector<double> f;
  if (method == rt::ident::ExcitationMethod::multisine) {
    for (auto k : multisine.excited) f.push_back(multisine.frequency_hz(k));
  } else {
    for (int k = 0; k < stepped.point_count; ++k) f.push_back(stepped.points[k].frequency_hz);
  }
  return f;
}

IdentificationPass sweep_pass(const IdentificationRequest& r) {
  IdentificationPass p;
  p.method = r.method;
  if (r.method == rt::ident::ExcitationMethod::multisine)
    p.multisine = r.multisine_schedule;
  else
    p.stepped = r.schedule;
  return p;
}

IdentificationPass refinement_pass(const IdentificationRequest& r, double coarse_mode_hz, double ts) {
  IdentificationPass p;
  p.method = r.method;
  if (r.method == rt::ident::ExcitationMethod::multisine) {
    rt::excite::MultisinePlan dense = r.multisine;
    dense.extra_frequencies_hz = rt::ident::refinement_frequencies(coarse_mode_hz, kRefineBandFraction, kRefinePoints);
    dense.points = 1;
    dense.f_min_hz = dense.f_max_hz = dense.extra_frequencies_hz.front();
    p.multisine = rt::excite::compile_multisine_plan(dense, ts);
  } else {
    p.stepped = rt::excite::compile_plan(refinement_plan(r.plan, coarse_mode_hz), ts);
  }
  return p;
}

namespace {

json multisine_json(const rt::excite::MultisinePlan& p) {
  return {{"inputs", {"x_D", "y_D", "x_ND", "y_ND"}},
          {"f_min_hz", p.f_min_hz},
          {"f_max_hz", p.f_max_hz},
          {"points", p.points},
          {"extra_frequencies_hz", p.extra_frequencies_hz},
          {"period_s", p.period_s},
          {"periods", p.periods},
          {"orthogonal_blocks", p.orthogonal_blocks},
          {"shaping_periods", p.shaping_periods},
          {"target_displacement_m", p.target_displacement_m},
          {"initial_amplitude_a", p.initial_amplitude_a},
          {"min_amplitude_a", p.min_amplitude_a},
          {"max_amplitude_a", p.max_amplitude_a},
          {"current_amplitude_limit_a", p.current_amplitude_limit_a},
          {"peak_fraction", p.peak_fraction},
          {"settle_s", p.settle_s},
          {"ramp_s", p.ramp_s},
          {"phase_seed", p.phase_seed},
          {"displacement_limit_m", p.displacement_limit_m},
          {"current_limit_a", p.current_limit_a},
          {"envelope_guard", p.envelope_guard}};
}

json stepped_sine_json(const rt::excite::SteppedSinePlan& p) {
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
          {"max_measure_s", p.max_measure_s}};
}

}  // namespace

json plan_json(const IdentificationRequest& r) {
  json out = r.method == rt::ident::ExcitationMethod::multisine ? multisine_json(r.multisine) : stepped_sine_json(r.plan);
  out["method"] = rt::ident::to_string(r.method);
  out["refine_mode"] = r.refine_mode;
  return out;
}

}  // namespace server::app
