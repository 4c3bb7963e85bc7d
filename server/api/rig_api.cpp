// Step V: rig state, lift-up, land, trip, rotate. 503 when no rig is running.
#include <cmath>

#include "server/api/routes.hpp"
#include "server/app/app_context.hpp"
#include "server/app/rotation_run.hpp"
#include "server/app/rig_service.hpp"
#include "server/http/json_body.hpp"
#include "server/http/problem.hpp"

namespace server::api {

namespace {
RigService& rig(AppContext& ctx) { return running_rig(ctx); }

/// `revolutions` of a rotate request: a whole number of turns in [1, kMaxRotationRevolutions]
/// (400 not a number or not whole, 422 out of range); the default when absent.
int whole_turns(const json& body) {
  const auto v = http::optional_number(body, "revolutions");
  if (!v) return kDefaultRotationRevolutions;
  if (*v != std::floor(*v))
    throw ApiError(400, "field 'revolutions' must be a whole number of turns (got " + std::to_string(*v) + ")", "revolutions");
  http::check_range("revolutions", *v, 1, kMaxRotationRevolutions);
  return static_cast<int>(*v);
}
}  // namespace

void register_rig_routes(http::Router& router, AppContext& ctx) {
  router.add({"GET", "/api/rig/state", http::Access::viewer, http::Execution::io_thread,
              [&ctx](ApiRequest&) { return ApiResponse::json(200, rig(ctx).state_json().dump()); },
              {"Rig state, active gain set, counters (cycles, overruns, late wake-ups, dropped telemetry, trips, touchdowns), last trip.", "", {}, {503}}});

  router.add({"POST", "/api/rig/liftup", http::Access::operator_control, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                const json body = http::parse_json_object_body(r);
                http::reject_unknown_fields(body, {"gainset_id", "profile", "ramp_s"});
                LiftRequest req;
                req.gain_set_id = http::optional_id(body, "gainset_id");
                req.profile = http::optional_string(body, "profile").value_or("step");
                if (req.profile != "step" && req.profile != "ramp")
                  throw ApiError(422, "field 'profile' must be step or ramp (got '" + req.profile + "')", "profile");
                if (auto v = http::optional_number(body, "ramp_s")) {
                  http::check_range("ramp_s", *v, 0.001, 10.0);
                  req.ramp_s = *v;
                }
                return ApiResponse::json(202, rig(ctx).liftup(req, r.principal->name).dump());
              },
              {"Step V: lift the rotor from the backup bearings with the given (or active) gain set; records a liftup run.",
               R"({"gainset_id":1,"profile":"ramp","ramp_s":0.2})", {}, {404, 409, 422, 503, 504}}});

  router.add({"POST", "/api/rig/land", http::Access::operator_control, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                http::reject_unknown_fields(http::parse_json_object_body(r), {});
                return ApiResponse::json(202, rig(ctx).land(r.principal->name).dump());
              },
              {"Land the rotor on the backup bearings.", "{}", {}, {409, 503, 504}}});

  router.add({"POST", "/api/rig/reset", http::Access::operator_control, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                http::reject_unknown_fields(http::parse_json_object_body(r), {});
                return ApiResponse::json(200, rig(ctx).reset(r.principal->name).dump());
              },
              {"After a trip: tripped → landed (also resets faulted drives). 409 unless tripped.", "{}", {}, {409, 503, 504}}});

  router.add({"POST", "/api/rig/trip", http::Access::operator_role, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                const json body = http::parse_json_object_body(r);
                http::reject_unknown_fields(body, {"reason"});
                const auto reason = http::optional_string(body, "reason").value_or("operator trip");
                return ApiResponse::json(200, rig(ctx).trip(reason, r.principal->name).dump());
              },
              {"Trip: currents off at once. Any operator may trip, with or without control.", R"({"reason":"test"})", {}, {503, 504}}});

  router.add({"POST", "/api/rig/rotate", http::Access::operator_control, http::Execution::io_thread,
              [&ctx](ApiRequest& r) {
                const json body = http::parse_json_object_body(r);
                http::reject_unknown_fields(body, {"speed_rpm", "revolutions"});
                RotationRequest req;
                req.speed_rpm = http::required_number(body, "speed_rpm");
                http::check_range("speed_rpm", req.speed_rpm, 0.0, 6000.0);
                req.revolutions = whole_turns(body);
                return ApiResponse::json(202, rig(ctx).rotate(req, r.principal->name).dump());
              },
              {"Rotate at speed_rpm (0 stops rotation) while levitating; the rotation run records `revolutions` whole turns "
               "(default 20, 1-1000, at most 120 s of recording at that speed) once the speed has settled.",
               R"({"speed_rpm":300,"revolutions":20})", {}, {409, 422, 503, 504}}});
}

}  // namespace server::api
