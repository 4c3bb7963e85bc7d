#pragma once
/// @file
/// RigService over rt::loop::RigRuntime, on whichever rig make_rig_bus chose (twin or EtherCAT).
/// Owns, in order of construction: the rig's bus, the runtime (the loop thread), the recorder, the
/// telemetry pump (telemetry_pump.hpp), the rotation runs (rotation_run.hpp) and step VI
/// (identification_service.hpp); shutdown() takes them down in reverse, landing the rotor first.
///
/// Step V commands go to the loop as rt::loop::Command under one mutex, so a lift-up and a gain
/// switch cannot interleave; the loop's answer comes before anything is stored. A command the loop
/// refuses, or one given in the wrong rig state, throws WrongState with the state or the loop's
/// reason; one the loop does not take in time throws NotTaken (never applied); either way nothing
/// changes. A trip bypasses the mutex and the command ring (RigRuntime::trip).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <mutex>
#include <string>

#include "rt/loop/rig_runtime.hpp"
#include "rt/model/machine_parameters.hpp"
#include "server/app/identification_service.hpp"
#include "server/app/recorder.hpp"
#include "server/app/rig_bus.hpp"
#include "server/app/rig_service.hpp"
#include "server/app/rotation_run.hpp"
#include "server/app/sample_taps.hpp"
#include "server/app/telemetry_pump.hpp"

namespace server::app {

class RuntimeRigService final : public RigService {
 public:
  RuntimeRigService(AppContext& ctx, const rt::model::MachineParameters& machine, std::unique_ptr<RigBus> rig_bus);
  ~RuntimeRigService() override;

  nlohmann::json state_json() const override;
  nlohmann::json liftup(const LiftRequest& request, const std::string& actor) override;
  nlohmann::json land(const std::string& actor) override;
  nlohmann::json reset(const std::string& actor) override;
  nlohmann::json trip(const std::string& reason, const std::string& actor) override;
  nlohmann::json rotate(const RotationRequest& request, const std::string& actor) override;
  double max_speed_rpm() const override;
  IdentificationService& identification() override { return *identification_; }
  void activate_gain_set(const db::GainSetRecord& gain_set, const std::string& actor) override;
  void shutdown() override;

 private:
  /// Before the loop starts: loads the stored active gain set if it is stable on the current model;
  /// otherwise clears the stored flag and logs a gain_set event saying which set, model and why.
  void load_stored_gain_set();
  nlohmann::json simple(rt::loop::CommandType type, const std::string& actor, nlohmann::json details);
  nlohmann::json send_logged(rt::loop::Command c, const std::string& actor, const nlohmann::json& details);
  void load_gains_locked(const db::GainSetRecord& gain_set);
  bool wait_for(std::initializer_list<rt::control::RigState> states, std::chrono::milliseconds timeout);
  /// Pump thread: stores and broadcasts a loop event and hands it to the recorder.
  void handle_event(const rt::loop::Event& e);
  /// What a command the loop did not accept means: WrongState (the loop refused it, its reason),
  /// NotTaken (the loop did not take it in time: nothing applied; 504 with the state) or
  /// Unavailable (no loop running).
  [[noreturn]] void throw_not_accepted(const rt::loop::SendResult& r, const std::string& command) const;

  /// How long a trip waits for the loop's confirmation; unconfirmed, it stays requested.
  static constexpr std::chrono::milliseconds kTripConfirmTimeout{1000};

  AppContext& ctx_;
  rt::model::MachineParameters machine_;
  std::unique_ptr<RigBus> rig_bus_;  // outlives runtime_, which exchanges with its bus
  rt::loop::RigRuntime runtime_;
  Recorder recorder_;
  std::mutex command_mutex_;
  std::atomic<bool> shut_down_{false};
  SampleTaps taps_;
  TelemetryPump pump_;
  RotationRuns rotations_;
  std::unique_ptr<IdentificationService> identification_;  // stopped first in shutdown()
};

}  // namespace server::app
