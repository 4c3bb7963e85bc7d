#pragma once
/// @file
/// Step VI in the server: one stepped-sine identification at a time on the live runtime, on its own
/// thread (never an I/O thread), with live progress and points over the stream hub, and the
/// evaluation (FRF, model overlay, first mode, ISO 14839-3/-2) stored with the run at the end —
/// also after an abort (finished points are kept). Owned by the rig service, which stops it before
/// it lands the rotor at shutdown.
///
/// Stream messages (docs/api.md): ident_progress (every 0.5 s wall and at the end), ident_point
/// (every finished point), ident_done (evaluation stored).

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "rt/model/machine_parameters.hpp"

namespace rt::loop {
class RigRuntime;
}

namespace server::app {

struct AppContext;
class SampleTaps;

/// What the service uses of the rig.
struct IdentificationRig {
  rt::loop::RigRuntime* runtime = nullptr;
  rt::model::MachineParameters machine;
  int latency_cycles = 1;  ///< bus latency: the plant the loop sees is H(z)·z^-latency
  SampleTaps* taps = nullptr;
  std::function<std::optional<std::int64_t>()> recording_run_id;  ///< the lift-up run recording samples
};

class IdentificationService {
 public:
  IdentificationService(AppContext& ctx, IdentificationRig rig);
  ~IdentificationService();
  IdentificationService(const IdentificationService&) = delete;
  IdentificationService& operator=(const IdentificationService&) = delete;

  /// Validates the body (400/422 naming the field), requires a levitating rotor and no running
  /// identification (409), creates the run and starts the job. Returns the 202 body.
  nlohmann::json start(const nlohmann::json& body, const std::string& actor);
  /// Progress of a run (live while it runs, the stored final progress after). 404 if the run is
  /// not an identification.
  nlohmann::json status(std::int64_t run_id) const;
  /// Requests a clean abort. 409 unless that run is running.
  nlohmann::json abort(std::int64_t run_id, const std::string& actor);
  /// GET /api/runs/{id}/frf: live points while running, the stored evaluation after.
  nlohmann::json frf(std::int64_t run_id) const;
  /// Aborts a running job and joins its thread (shutdown; idempotent).
  void stop();
  bool running() const;

 private:
  struct Job;
  void run_job(std::shared_ptr<Job> job);
  /// `final_status`: the status the job is about to take (the stored form is written before it is set).
  nlohmann::json progress_json_locked(const Job& job, const std::string* final_status = nullptr) const;

  AppContext& ctx_;
  IdentificationRig rig_;
  mutable std::mutex mutex_;
  std::shared_ptr<Job> job_;  // the current or last job
  std::thread thread_;
  bool stopped_ = false;
};

/// GET /api/runs/{id}/frf of a stored identification run (no live part). 404 if not one.
nlohmann::json stored_frf_json(const AppContext& ctx, std::int64_t run_id);

}  // namespace server::app
