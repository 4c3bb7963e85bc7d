#pragma once
/// @file
/// Runs an identification on the realtime loop — the job-level API the server wires to
/// `POST /api/identifications`, for either excitation method (rt/ident/excitation_session.hpp).
///
/// Two drivers:
///   run_identification_virtual  drives a `RigLoop` cycle by cycle in virtual time (twin, tests,
///                               benchmark); the loop must be levitating; the session's off-cycle
///                               work runs between cycles
///   run_identification_runtime  on a running `RigRuntime` (wall clock: rig, or twin at 20 kHz),
///                               polling progress (and doing the off-cycle work) every `poll_interval`,
///                               every millisecond while the session awaits its off-cycle work
/// Both send identify_begin, run until the plan finishes or aborts (envelope, request, or the rig
/// leaving `identifying`, e.g. a trip), send identify_end, and return every finished point.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rt/ident/excitation_session.hpp"
#include "rt/loop/cycle_clock.hpp"
#include "rt/loop/rig_loop.hpp"
#include "rt/loop/rig_runtime.hpp"

namespace rt::ident {

/// Progress as the server shows it (bar, time left, live FRF from `records_published`).
struct IdentificationProgress {
  std::uint32_t records_published = 0;
  std::uint32_t records_planned = 0;
  double elapsed_s = 0.0;            ///< rig time since the excitation started
  double planned_s = 0.0;            ///< nominal plan length (rig time, without adaptation repeats)
  double fraction = 0.0;             ///< elapsed / planned, ≤ 1 until finished
  excite::RunStatus status = excite::RunStatus::idle;
};
/// Return false to request a clean abort. Read records [0, progress.records_published) from the session.
using SessionProgressCallback = std::function<bool(const IdentificationProgress&, const IdentificationSession&)>;

struct IdentificationOutcome {
  bool started = false;
  std::string error;                          ///< why it did not start (loop state, command refused)
  excite::RunStatus status = excite::RunStatus::idle;
  excite::AbortReason abort_reason = excite::AbortReason::none;
  excite::AbortSnapshot abort_at;             ///< where it stopped, when aborted
  std::string stop_detail;                    ///< e.g. "rig left identifying: tripped"
  std::vector<excite::PointRecord> records;   ///< every finished point
  std::optional<excite::DistortionReport> distortion;  ///< the multisine's nonlinear distortion level
  double peak_current_a = 0.0;                ///< largest |current demand| of any excited cycle
  double peak_displacement_m = 0.0;           ///< largest |position| of any excited cycle
  double rig_time_s = 0.0;                    ///< time the run takes on the rig (cycles × T_s)
  double wall_time_s = 0.0;                   ///< CPU wall time spent
};

/// Virtual time. `progress_every_s` = rig time between callbacks.
IdentificationOutcome run_identification_virtual(rt::loop::RigLoop& loop, rt::loop::CycleClock& clock,
                                                 IdentificationSession& session, const SessionProgressCallback& progress = {},
                                                 double progress_every_s = 0.5);

/// Wall clock on a running runtime.
IdentificationOutcome run_identification_runtime(rt::loop::RigRuntime& runtime, IdentificationSession& session,
                                                 const SessionProgressCallback& progress = {},
                                                 std::chrono::milliseconds poll_interval = std::chrono::milliseconds(100));

/// Every published record of a session (safe while it runs).
std::vector<excite::PointRecord> collect_records(const IdentificationSession& session);

/// The stepped-sine driver the server's identification job calls: the progress callback gets the
/// generator itself (its records and schedule).
using ExcitationSession = SteppedSineSession;
using ProgressCallback = std::function<bool(const IdentificationProgress&, const excite::SteppedSine&)>;
IdentificationOutcome run_identification_runtime(rt::loop::RigRuntime& runtime, SteppedSineSession& session,
                                                 const ProgressCallback& progress,
                                                 std::chrono::milliseconds poll_interval);

}  // namespace rt::ident
