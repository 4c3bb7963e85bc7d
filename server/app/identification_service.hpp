#pragma once
/// @file
/// Step VI in the server: one identification at a time on the live runtime. start() checks the
/// rig, opens the run and starts an IdentificationJob (identification_job.hpp) on its own thread
/// (never an I/O thread). The job announces progress and points through the IdentificationAnnouncer
/// in AppContext (the API layer's stream messages, docs/api.md) and stores the evaluation with the
/// run at the end, also after an abort (finished points are kept). Owned by the rig service, which
/// stops it before it lands the rotor at shutdown.

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "db/records.hpp"
#include "rt/model/machine_parameters.hpp"
#include "server/app/identification_job.hpp"
#include "server/app/identification_plan.hpp"

namespace rt::loop {
class RigRuntime;
}

namespace server::app {

struct AppContext;
class SampleTaps;
class Recorder;

/// What the service uses of the rig.
struct IdentificationRig {
  rt::loop::RigRuntime* runtime = nullptr;
  rt::model::MachineParameters machine;
  int latency_cycles = 1;  ///< bus latency: the plant the loop sees is H(z)·z^-latency
  SampleTaps* taps = nullptr;
  std::function<std::optional<std::int64_t>()> recording_run_id;  ///< the lift-up run recording samples
  Recorder* recorder = nullptr;  ///< keeps and retries a run end the store refused (null: said on stderr)
};

/// What start() reports besides the job's first progress.
struct IdentificationStart {
  JobProgress progress;
  rt::ident::ExcitationMethod method = rt::ident::ExcitationMethod::multisine;
  std::vector<double> frequencies_hz;              ///< the sweep's grid
  std::vector<rt::excite::ExcitationInput> inputs;
  std::optional<std::int64_t> parent_run_id;       ///< the lift-up recording it runs in
  double nominal_s = 0.0;                          ///< the plan's nominal length, rig s
};

class IdentificationService {
 public:
  /// Throws std::logic_error when ctx has no identification announcer.
  IdentificationService(AppContext& ctx, IdentificationRig rig);
  ~IdentificationService();
  IdentificationService(const IdentificationService&) = delete;
  IdentificationService& operator=(const IdentificationService&) = delete;

  /// Requires a levitating rotor (WrongState) and no running identification (Busy; Unavailable
  /// while shutting down), creates the run and starts the job.
  IdentificationStart start(IdentificationRequest request, const std::string& actor);
  /// The current or last job, if it belongs to `run_id` (live progress and points); null otherwise
  /// (the run's stored form is then the answer).
  std::shared_ptr<const IdentificationJob> job_of(std::int64_t run_id) const;
  /// Requests a clean abort. NotFound unless an identification run; WrongState unless it is running.
  void abort(std::int64_t run_id, const std::string& actor);
  /// Aborts a running job and joins its thread (shutdown; idempotent).
  void stop();
  bool running() const;
  /// The machine the rig runs (limits of a request: T_s, clearance, drive current limit).
  const rt::model::MachineParameters& machine() const { return rig_.machine; }

 private:
  AppContext& ctx_;
  IdentificationRig rig_;
  mutable std::mutex mutex_;
  std::shared_ptr<IdentificationJob> job_;  // the current or last job
  std::thread thread_;
  bool stopped_ = false;
};

/// The stored run `run_id` if it is an identification; NotFound otherwise.
db::RunRecord identification_run_record(const AppContext& ctx, std::int64_t run_id);

}  // namespace server::app
