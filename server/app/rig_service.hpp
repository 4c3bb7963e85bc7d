#pragma once
/// @file
/// The server's side of the rig, as the API sees it: state, step V commands, rotation runs, step VI.
/// The one implementation is RuntimeRigService (runtime_rig_service.hpp). A command refused in
/// the rig's state or by the loop throws WrongState (errors.hpp) with the loop's reason.

#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "db/records.hpp"

namespace server::app {

struct AppContext;
class IdentificationService;

struct LiftRequest {
  std::optional<std::int64_t> gain_set_id;
  std::string profile = "step";  ///< "step" | "ramp"
  double ramp_s = 0.2;
};

/// `POST /api/rig/rotate`.
struct RotationRequest {
  double speed_rpm = 0.0;  ///< commanded speed, r/min; 0 stops rotation
  int revolutions = 20;    ///< whole turns the rotation run records once the speed has settled (kDefaultRotationRevolutions)
};

class RigService {
 public:
  /// Starts the rig selected by ctx.config.rig. Throws std::runtime_error naming what is missing.
  static std::unique_ptr<RigService> create(AppContext& ctx);
  virtual ~RigService() = default;

  virtual nlohmann::json state_json() const = 0;
  virtual nlohmann::json liftup(const LiftRequest& request, const std::string& actor) = 0;
  virtual nlohmann::json land(const std::string& actor) = 0;
  /// tripped → landed (also resets faulted drives).
  virtual nlohmann::json reset(const std::string& actor) = 0;
  virtual nlohmann::json trip(const std::string& reason, const std::string& actor) = 0;
  /// Rotates at speed_rpm (0 stops) and records a "rotation" run of `revolutions` turns
  /// (rotation_run.hpp); FieldError naming speed_rpm above the configured maximum, or revolutions
  /// when the turns would take longer than kMaxRotationRecordS at that speed.
  /// Answer: {accepted, cycle, run_id|null, revolutions|null}.
  virtual nlohmann::json rotate(const RotationRequest& request, const std::string& actor) = 0;
  virtual double max_speed_rpm() const = 0;
  /// Step VI on this rig's runtime.
  virtual IdentificationService& identification() = 0;
  virtual void activate_gain_set(const db::GainSetRecord& gain_set, const std::string& actor) = 0;
  /// Lands the rotor (trips it if landing does not finish in time), closes recordings, stops.
  virtual void shutdown() = 0;
};

}  // namespace server::app
