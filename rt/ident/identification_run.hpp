#pragma once
/// @file
/// Runs a stepped-sine identification on the realtime loop — the job-level API the server wires to
/// `POST /api/identifications`.
///
/// `ExcitationSession` owns the generator and plugs it into the loop's excitation hook
/// (rt/loop/rig_loop.hpp, step 5 of the cycle): each identifying cycle it hands the decoded
/// positions and the controller's current demands to `SteppedSine::step`, which adds the sine to
/// one demand in place and accumulates the lock-in. The session must outlive the run; it is
/// unhooked before the functions below return.
///
/// Two drivers:
///   run_identification_virtual  drives a `RigLoop` cycle by cycle in virtual time (twin, tests,
///                               benchmark); the loop must be levitating
///   run_identification_runtime  on a running `RigRuntime` (wall clock: rig, or twin at 20 kHz),
///                               polling progress every `poll_interval`
/// Both send identify_begin, run until the plan finishes or aborts (envelope, request, or the rig
/// leaving `identifying`, e.g. a trip), send identify_end, and return every finished point.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "rt/excite/stepped_sine.hpp"
#include "rt/loop/cycle_clock.hpp"
#include "rt/loop/rig_loop.hpp"
#include "rt/loop/rig_runtime.hpp"

namespace rt::ident {

class ExcitationSession final : public rt::loop::ExcitationHook {
 public:
  explicit ExcitationSession(const excite::SteppedSineSchedule& schedule);
  void add(const rt::loop::ExcitationContext& context, rt::control::RadialVector& radial_a,
           double& axial_a) noexcept override;
  excite::SteppedSine& generator() { return *generator_; }
  const excite::SteppedSine& generator() const { return *generator_; }

 private:
  std::unique_ptr<excite::SteppedSine> generator_;  // large fixed arrays: on the heap, built off the cycle
};

/// Progress as the server shows it (bar, time left, live FRF from `records_published`).
struct IdentificationProgress {
  std::uint32_t records_published = 0;
  std::uint32_t records_planned = 0;
  double elapsed_s = 0.0;            ///< rig time since the excitation started
  double planned_s = 0.0;            ///< nominal plan length (rig time, without adaptation repeats)
  double fraction = 0.0;             ///< elapsed / planned, ≤ 1 until finished
  excite::RunStatus status = excite::RunStatus::idle;
};
/// Return false to request a clean abort.
using ProgressCallback = std::function<bool(const IdentificationProgress&, const excite::SteppedSine&)>;

struct IdentificationOutcome {
  bool started = false;
  std::string error;                          ///< why it did not start (loop state, command refused)
  excite::RunStatus status = excite::RunStatus::idle;
  excite::AbortReason abort_reason = excite::AbortReason::none;
  excite::AbortSnapshot abort_at;             ///< where it stopped, when aborted
  std::string stop_detail;                    ///< e.g. "rig left identifying: tripped"
  std::vector<excite::PointRecord> records;   ///< every finished point
  double rig_time_s = 0.0;                    ///< time the run takes on the rig (cycles × T_s)
  double wall_time_s = 0.0;                   ///< CPU wall time spent
};

/// Virtual time. `progress_every_s` = rig time between callbacks.
IdentificationOutcome run_identification_virtual(rt::loop::RigLoop& loop, rt::loop::CycleClock& clock,
                                                 ExcitationSession& session, const ProgressCallback& progress = {},
                                                 double progress_every_s = 0.5);

/// Wall clock on a running runtime.
IdentificationOutcome run_identification_runtime(rt::loop::RigRuntime& runtime, ExcitationSession& session,
                                                 const ProgressCallback& progress = {},
                                                 std::chrono::milliseconds poll_interval = std::chrono::milliseconds(100));

}  // namespace rt::ident
