#pragma once
/// @file
/// Honest time left of an identification pass: it learns each point's real duration while
/// the run goes (the nominal schedule leaves out adaptation repeats, coherence extensions and the
/// envelope guard's back-offs). The algorithm and how well it predicts are in docs/ident.md,
/// "Time left"; the prior 2.1 and its weight of 5 nominal seconds are the defaults below.
///
/// The multisine's schedule is deterministic but for guard back-offs and the waits for its shaped
/// tables: each block (its lines' records together) is predicted as its nominal length × r with
/// the prior r₀ = 1, and r learned from the blocks measured (their records end together).

#include <cstdint>
#include <vector>

#include "rt/excite/multisine_plan.hpp"
#include "rt/excite/stepped_sine.hpp"

namespace server::app {

class IdentificationEta {
 public:
  explicit IdentificationEta(const rt::excite::SteppedSineSchedule& schedule, double prior_ratio = 2.1,
                             double prior_weight_s = 5.0);
  explicit IdentificationEta(const rt::excite::MultisineSchedule& schedule);

  /// The next record in schedule order finished at `end_rig_s` (rig s since the excitation began,
  /// from its sample stamp). Records past the schedule's end are ignored.
  void record_finished(double end_rig_s);
  /// One progress poll: rig time and wall time since the excitation began.
  void observe(double rig_elapsed_s, double wall_elapsed_s);
  std::uint32_t records_finished() const { return published_; }

  double rig_elapsed_s() const { return rig_elapsed_s_; }
  double wall_elapsed_s() const { return wall_elapsed_s_; }
  double rig_time_left_s() const;
  double wall_time_left_s() const { return rig_time_left_s() * wall_per_rig(); }
  /// Whole run, wall seconds (elapsed + left); before any observation the prior estimate.
  double planned_wall_s() const { return wall_elapsed_s_ + wall_time_left_s(); }
  double planned_rig_s() const { return rig_elapsed_s_ + rig_time_left_s(); }
  double fraction() const;
  double nominal_total_s() const { return nominal_total_s_; }
  /// Measured / nominal over the finished points (the prior before any).
  double ratio() const;
  /// Predicted duration of one point at `frequency_hz` (rig s): the mean measured duration of the
  /// finished points within ±25 % of it, else the nearest schedule point's prediction. Used for
  /// the refinement pass, whose frequencies are known only after the sweep.
  double point_s_near(double frequency_hz) const;

  /// Wall seconds per rig second observed so far (1 before 0.2 s of rig time).
  double wall_per_rig() const;

 private:
  double predicted_s(std::size_t record) const;

  std::vector<double> nominal_s_;   // per record, schedule order
  std::vector<double> measured_s_;  // per finished record
  std::vector<double> frequency_hz_;  // per record
  int points_per_input_ = 1;
  double nominal_total_s_ = 0.0;
  double prior_ratio_, prior_weight_s_;
  std::uint32_t published_ = 0;
  double last_end_rig_s_ = 0.0;     // end of the last finished record
  double nominal_done_s_ = 0.0;
  double rig_elapsed_s_ = 0.0, wall_elapsed_s_ = 0.0;
};

}  // namespace server::app
