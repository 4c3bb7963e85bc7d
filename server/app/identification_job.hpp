#pragma once
/// @file
/// One step VI identification on the live runtime, run on its own thread by IdentificationService.
/// Its phases, in order, one method each:
///
///   1. orbit     0-peak orbit of the levitating rotor over kOrbitWindowS (ISO 14839-2)
///   2. sweep     the request's plan, either method, on the loop (rt::ident::run_identification_runtime)
///   3. refine    with refine_mode, a dense pass of the same method around the first mode the sweep
///                found (identification_plan.hpp holds the policy)
///   4. evaluate  FRF, model overlay, first mode, ISO 14839-3/-2 (identification_results.hpp)
///   5. store and announce   the evaluation and final progress stored with the run, then announced
///
/// An abort (request, envelope, the rig leaving `identifying`) ends phase 2 or 3 and goes on with
/// 4 and 5 on the points finished so far. The run's status becomes final only once it is stored,
/// so a client that sees `completed` may use the stored run at once (retune).
///
/// Everything a reader sees of a running job (JobProgress, the live points) sits in one struct
/// under one lock; the time left is IdentificationEta's (identification_eta.hpp).

#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rt/excite/stepped_sine.hpp"
#include "rt/ident/identification_run.hpp"
#include "server/app/identification_eta.hpp"
#include "server/app/identification_plan.hpp"
#include "server/app/identification_results.hpp"

namespace server::app {

struct AppContext;
class IdentificationAnnouncer;
struct IdentificationRig;

enum class JobStatus : std::uint8_t { running, completed, aborted, failed };
enum class JobPhase : std::uint8_t { orbit, sweep, refine, estimating, done };
/// Why the excitation stopped early (`none` when it did not).
enum class JobAbortReason : std::uint8_t { none, displacement_envelope, current_envelope, requested, rig_left_identifying };

/// The one text form of each, used where the value leaves the server (JSON, the store's run status).
const char* to_string(JobStatus status);
const char* to_string(JobPhase phase);
const char* to_string(JobAbortReason reason);

/// What a reader sees of a job at one moment. Wall times are seconds since the excitation began
/// (left: IdentificationEta's estimate, with the refinement pass to come); rig times are loop time.
struct JobProgress {
  std::int64_t run_id = 0;
  JobStatus status = JobStatus::running;
  JobPhase phase = JobPhase::orbit;
  double elapsed_s = 0.0;
  double time_left_s = 0.0;
  double rig_elapsed_s = 0.0;
  double rig_time_left_s = 0.0;
  std::uint32_t records_published = 0;
  std::uint32_t records_planned = 0;  ///< including the refinement pass once known
  std::optional<PointInProgress> current;
  JobAbortReason abort_reason = JobAbortReason::none;
  std::string detail;

  bool finished() const { return status != JobStatus::running; }
};

/// The time-left estimator of a pass (identification_eta.hpp), for its method.
IdentificationEta eta_of(const IdentificationPass& pass);

class IdentificationJob {
 public:
  IdentificationJob(AppContext& ctx, const IdentificationRig& rig, IdentificationAnnouncer& announcer,
                    std::int64_t run_id, IdentificationRequest request, std::string actor);
  IdentificationJob(const IdentificationJob&) = delete;
  IdentificationJob& operator=(const IdentificationJob&) = delete;

  /// The job thread: every phase in order; returns once the run is stored and announced.
  void run();
  /// Asks for a clean abort (any thread): the excitation ramps down, finished points are kept.
  void request_abort() { abort_requested_ = true; }

  std::int64_t run_id() const { return run_id_; }
  const IdentificationRequest& request() const { return request_; }
  bool running() const;
  /// run() has returned: its thread only needs joining.
  bool thread_finished() const { return thread_finished_; }
  JobProgress progress() const;
  /// Every finished point so far, in publication order (index = position).
  std::vector<rt::excite::PointRecord> points() const;

 private:
  OrbitPeaks measure_orbit();
  /// Runs one pass and adds its records; false when the job must not go on (see accept()).
  bool sweep(const IdentificationPass& pass, JobPhase phase);
  void refine();
  IdentificationEvaluation evaluate(const OrbitPeaks& orbit);
  void store_and_announce(IdentificationEvaluation evaluation);
  void fail(const std::string& why);

  /// Takes what the session published since the last call (its progress callback).
  bool on_pass_progress(const rt::ident::IdentificationProgress& p, const rt::ident::IdentificationSession& session,
                        const IdentificationPass& pass, double pass_wall_s);
  /// Records how a pass ended; false if it did not finish its plan.
  bool accept(const rt::ident::IdentificationOutcome& outcome);
  JobProgress progress_locked(std::optional<JobStatus> final_status = std::nullopt) const;
  void announce_progress();

  AppContext& ctx_;
  const IdentificationRig& rig_;
  IdentificationAnnouncer& announcer_;
  const std::int64_t run_id_;
  const IdentificationRequest request_;
  const std::string actor_;
  std::atomic<bool> abort_requested_{false};
  std::atomic<bool> thread_finished_{false};

  // The job thread's own: every record of every pass, the totals, the outcome so far.
  std::vector<rt::excite::PointRecord> records_;
  double rig_time_s_ = 0.0;
  double wall_time_s_ = 0.0;
  double peak_current_a_ = 0.0;     // every excited cycle of every pass
  std::optional<rt::excite::DistortionReport> distortion_;   // the multisine's sweep
  JobStatus outcome_ = JobStatus::completed;
  std::string outcome_detail_;

  /// What readers see; guarded by mutex_.
  struct Shared {
    explicit Shared(const IdentificationPass& first) : eta(eta_of(first)), records_planned(first.records_planned()) {}
    JobStatus status = JobStatus::running;
    JobPhase phase = JobPhase::orbit;
    JobAbortReason abort_reason = JobAbortReason::none;
    std::string detail;
    IdentificationEta eta;                      ///< of the pass in progress
    double rig_elapsed_before_s = 0.0;          ///< rig time of earlier passes
    double wall_elapsed_before_s = 0.0;
    std::uint32_t records_planned = 0;
    std::uint32_t record_offset = 0;            ///< points of earlier passes
    std::vector<rt::excite::PointRecord> points;  ///< publication order
    std::optional<PointInProgress> current;
  };
  mutable std::mutex mutex_;
  Shared shared_;
};

/// How a job reaches clients and the stored run. The API layer implements it (the JSON shapes and
/// stream messages of docs/api.md); the job calls it from its own thread.
class IdentificationAnnouncer {
 public:
  virtual ~IdentificationAnnouncer() = default;
  /// Every kProgressEveryS while measuring, at each phase change and at the end (ident_progress).
  virtual void progress(const JobProgress& progress) = 0;
  /// Each finished point (ident_point); `index` = publication order.
  virtual void point(std::int64_t run_id, const rt::excite::PointRecord& record, std::uint32_t index) = 0;
  /// The run is stored (ident_done); `metrics` is null when the job failed.
  virtual void done(std::int64_t run_id, JobStatus status, const std::string& detail, const nlohmann::json& metrics) = 0;
  /// The final progress as stored with the run (metrics "progress"), the document
  /// GET /api/identifications/{run_id} serves once the job is gone.
  virtual nlohmann::json progress_document(const JobProgress& progress) const = 0;
};

}  // namespace server::app
