#include "server/api/identification_request.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "server/http/json_body.hpp"
#include "server/http/problem.hpp"

namespace server::api {

using nlohmann::json;
using http::ApiError;

namespace {

/// Reads an optional number in [min, max] into `target`.
void number(const json& body, const char* field, double min, double max, double& target) {
  if (auto v = http::optional_number(body, field)) {
    http::check_range(field, *v, min, max);
    target = *v;
  }
}

void integer(const json& body, const char* field, int min, int max, int& target) {
  if (auto v = http::optional_number(body, field)) {
    if (*v != std::floor(*v)) throw ApiError(400, std::string("field '") + field + "' must be an integer", field);
    http::check_range(field, *v, min, max);
    target = static_cast<int>(*v);
  }
}

}  // namespace

app::IdentificationRequest parse_identification_request(const json& body, const rt::model::MachineParameters& machine) {
  http::reject_unknown_fields(body, {"method", "inputs", "f_min_hz", "f_max_hz", "points", "extra_frequencies_hz",
                                     "target_displacement_m", "initial_amplitude_a", "min_amplitude_a",
                                     "max_amplitude_a", "current_amplitude_limit_a", "displacement_limit_m",
                                     "current_limit_a", "envelope_guard", "blocks", "settle_periods",
                                     "max_relative_std", "max_measure_s", "period_s", "periods", "orthogonal_blocks",
                                     "shaping_periods", "peak_fraction", "settle_s", "ramp_s", "phase_seed",
                                     "refine_mode"});
  app::IdentificationRequest out;
  if (body.contains("method") && !body["method"].is_null()) {
    const json& m = body["method"];
    if (!m.is_string()) throw ApiError(400, "field 'method' must be \"multisine\" or \"stepped_sine\"", "method");
    const auto name = m.get<std::string>();
    if (name == "multisine")
      out.method = rt::ident::ExcitationMethod::multisine;
    else if (name == "stepped_sine")
      out.method = rt::ident::ExcitationMethod::stepped_sine;
    else
      throw ApiError(422, "field 'method' must be \"multisine\" or \"stepped_sine\" (got '" + name + "')", "method");
  }
  const bool multisine = out.method == rt::ident::ExcitationMethod::multisine;
  // The fields of the other method are refused rather than ignored: the request would not do what it says.
  const std::vector<const char*> stepped_only = {"blocks", "settle_periods", "max_relative_std", "max_measure_s"};
  const std::vector<const char*> multisine_only = {"period_s", "periods", "orthogonal_blocks", "shaping_periods",
                                                   "peak_fraction", "settle_s", "ramp_s", "phase_seed"};
  for (const char* f : multisine ? stepped_only : multisine_only)
    if (body.contains(f) && !body[f].is_null())
      throw ApiError(422, std::string("field '") + f + "' belongs to method " + (multisine ? "stepped_sine" : "multisine") +
                              " (this request's method is " + rt::ident::to_string(out.method) + ")", f);

  auto& p = out.plan;
  auto& ms = out.multisine;
  const double nyquist_hz = 0.45 / machine.sample_time_s;
  if (body.contains("inputs") && !body["inputs"].is_null()) {
    const json& list = body["inputs"];
    if (!list.is_array()) throw ApiError(400, "field 'inputs' must be an array of input names", "inputs");
    if (list.empty()) throw ApiError(422, "field 'inputs' must name at least one input", "inputs");
    p.inputs.clear();
    for (const auto& item : list) {
      if (!item.is_string()) throw ApiError(400, "field 'inputs' must hold strings (got " + item.dump() + ")", "inputs");
      const auto name = item.get<std::string>();
      const auto in = rt::excite::input_from_name(name);
      if (!in) throw ApiError(422, "field 'inputs' has unknown input '" + name + "' (use x_D, y_D, x_ND, y_ND, z)", "inputs");
      if (std::find(p.inputs.begin(), p.inputs.end(), *in) != p.inputs.end())
        throw ApiError(422, "field 'inputs' names '" + name + "' twice", "inputs");
      p.inputs.push_back(*in);
    }
    const bool all_radial = p.inputs.size() == 4 && std::find(p.inputs.begin(), p.inputs.end(), rt::excite::ExcitationInput::axial) == p.inputs.end();
    if (multisine && !all_radial)
      throw ApiError(422, "field 'inputs': the multisine excites x_D, y_D, x_ND and y_ND together; use method "
                          "stepped_sine for other inputs", "inputs");
  }
  // Fields both methods share go into both plans (each keeps its own defaults where not given).
  const auto shared_number = [&](const char* field, double min, double max, double& stepped, double& multi) {
    number(body, field, min, max, stepped);
    number(body, field, min, max, multi);
  };
  shared_number("f_min_hz", 0.1, nyquist_hz, p.f_min_hz, ms.f_min_hz);
  shared_number("f_max_hz", 0.1, nyquist_hz, p.f_max_hz, ms.f_max_hz);
  if (p.f_max_hz < p.f_min_hz)
    throw ApiError(422, "field 'f_max_hz' (" + std::to_string(p.f_max_hz) + ") must not be below f_min_hz (" +
                            std::to_string(p.f_min_hz) + ")", "f_max_hz");
  integer(body, "points", 1, rt::excite::kMaxPoints, p.points);
  integer(body, "points", 1, rt::excite::kMaxPoints, ms.points);
  if (body.contains("extra_frequencies_hz") && !body["extra_frequencies_hz"].is_null()) {
    const json& list = body["extra_frequencies_hz"];
    if (!list.is_array()) throw ApiError(400, "field 'extra_frequencies_hz' must be an array of numbers", "extra_frequencies_hz");
    for (const auto& f : list) {
      if (!f.is_number()) throw ApiError(400, "field 'extra_frequencies_hz' must hold numbers (got " + f.dump() + ")", "extra_frequencies_hz");
      http::check_range("extra_frequencies_hz", f.get<double>(), 0.1, nyquist_hz);
      p.extra_frequencies_hz.push_back(f.get<double>());
    }
    ms.extra_frequencies_hz = p.extra_frequencies_hz;
  }
  shared_number("target_displacement_m", 1e-8, 50e-6, p.target_displacement_m, ms.target_displacement_m);
  shared_number("initial_amplitude_a", 1e-4, machine.drive_current_limit_a, p.initial_amplitude_a, ms.initial_amplitude_a);
  shared_number("min_amplitude_a", 1e-5, machine.drive_current_limit_a, p.min_amplitude_a, ms.min_amplitude_a);
  shared_number("max_amplitude_a", 1e-4, machine.drive_current_limit_a, p.max_amplitude_a, ms.max_amplitude_a);
  shared_number("current_amplitude_limit_a", 1e-3, machine.drive_current_limit_a, p.current_amplitude_limit_a,
                ms.current_amplitude_limit_a);
  shared_number("displacement_limit_m", 1e-6, machine.backup_clearance_m, p.displacement_limit_m, ms.displacement_limit_m);
  shared_number("current_limit_a", 0.1, machine.drive_current_limit_a, p.current_limit_a, ms.current_limit_a);
  shared_number("envelope_guard", 0.1, 1.0, p.envelope_guard, ms.envelope_guard);
  // stepped sine only
  integer(body, "blocks", 2, 64, p.blocks);
  number(body, "settle_periods", 0.0, 100.0, p.settle_periods);
  number(body, "max_relative_std", 1e-4, 1.0, p.max_relative_std);
  number(body, "max_measure_s", 0.0, 10.0, p.max_measure_s);
  // multisine only
  number(body, "period_s", 0.01, 20.0, ms.period_s);
  integer(body, "periods", 2, 64, ms.periods);
  integer(body, "orthogonal_blocks", 4, 16, ms.orthogonal_blocks);
  integer(body, "shaping_periods", 0, 5, ms.shaping_periods);
  number(body, "peak_fraction", 0.01, 1.0, ms.peak_fraction);
  number(body, "settle_s", 0.0, 10.0, ms.settle_s);
  number(body, "ramp_s", 0.0, 1.0, ms.ramp_s);
  if (auto v = http::optional_number(body, "phase_seed")) {
    if (*v != std::floor(*v) || *v < 0 || *v > 9.0e15) throw ApiError(422, "field 'phase_seed' must be an integer >= 0", "phase_seed");
    ms.phase_seed = static_cast<std::uint64_t>(*v);
  }
  if (body.contains("refine_mode") && !body["refine_mode"].is_null()) {
    if (!body["refine_mode"].is_boolean()) throw ApiError(400, "field 'refine_mode' must be true or false", "refine_mode");
    out.refine_mode = body["refine_mode"].get<bool>();
  }
  if (p.max_amplitude_a < p.min_amplitude_a)
    throw ApiError(422, "field 'max_amplitude_a' must not be below min_amplitude_a", "max_amplitude_a");
  try {
    if (multisine)
      out.multisine_schedule = rt::excite::compile_multisine_plan(ms, machine.sample_time_s);
    else
      out.schedule = rt::excite::compile_plan(p, machine.sample_time_s);
  } catch (const rt::excite::PlanError& e) {
    throw ApiError(422, std::string("plan refused: ") + e.what(), e.field());
  }
  return out;
}

}  // namespace server::api
