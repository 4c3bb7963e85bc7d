#pragma once
/// @file
/// Step IV in the server: a lift-up in virtual time on the design model (10)+(11) with gravity and
/// the backup stop (rt::bus::DesignModelBus, rt::loop::run_liftup), judged against the limits of
/// liftup_requirements.hpp and stored as a `liftup_sim` run with every trace at the loop's rate.

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "rt/loop/liftup.hpp"
#include "server/app/app_context.hpp"

namespace server::app {

struct LiftupSimulationRequest {
  std::optional<std::int64_t> gain_set_id;  ///< the active gain set when absent
  std::string profile = "step";             ///< stored with the run: "step" | "ramp"
  rt::loop::LiftupOptions options;          ///< duration, profile, ramp time
};

struct LiftupSimulation {
  std::int64_t run_id = 0;
  std::int64_t gain_set_id = 0;
  std::int64_t model_id = 0;        ///< the model the gain set was designed on (the one simulated)
  rt::loop::LiftupResult result;    ///< traces at the loop's rate, per-end metrics, pass
  nlohmann::json metrics;           ///< as stored with the run (with metrics.requirements)
};

/// NotFound naming gainset_id for an unknown gain set; FieldError (malformed) when none is given
/// and none is active; Rejected when its matrices do not form a runtime gain set.
LiftupSimulation simulate_liftup(AppContext& ctx, const LiftupSimulationRequest& request, const std::string& actor);

/// The stored channels of a simulation run, in storage order, and channel `c` of its traces at k.
const std::array<const char*, 12>& liftup_simulation_channels();
double liftup_trace_value(const rt::loop::LiftupTraces& traces, std::size_t channel, std::size_t k);

}  // namespace server::app
