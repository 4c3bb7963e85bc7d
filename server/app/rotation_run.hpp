#pragma once
/// @file
/// Rotation test runs (paper section 5.2): after `POST /api/rig/rotate` the rig service commands
/// the speed and RotationRuns opens a run of kind "rotation", which a RotationRunTap records from
/// the telemetry pump. At most one rotation run is open; a new speed or a stop ends it.
///
/// Sequence: wait until the loop reports `rotating` and the measured speed is within 3 % of the
/// command for `settle_s` (loop time), then record `revolutions` whole turns (rotor angle advanced
/// by 2π·revolutions) of x/y per end, the measured levitation currents turned into the stationary
/// αβ frame, i_α + j i_β = (i_d + j i_q)·e^{jθ_e}, θ_e = p·θ_m + θ_0 (rt/loop/frame_transform.hpp),
/// and the rotor angle, at the loop's full rate in chunks of 2000 samples.
/// Metrics: the synchronous (1×) component of each sensor by lock-in at the rotor angle over the
/// recorded whole turns, X₁ = (2/N)·Σ (x_n − x̄)·e^{−jθ_n}; `sync_amplitude_m` per end = max(|X₁|,
/// |Y₁|); the orbit's 0-peak about the reference, max |(x − x_ref, y − y_ref)|, with its ISO 14839-2
/// zone. Fails (status `failed`) if the rig leaves `rotating`, never settles within `timeout_s`,
/// or has not turned `revolutions` times within `record_timeout_s` of the start of recording
/// (rotation_record_timeout_s: the time the turns take at the commanded speed, with margin), so a
/// run at a low speed or with many turns still ends.

#include <array>
#include <complex>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "db/records.hpp"
#include "rt/loop/frame_transform.hpp"
#include "server/app/rig_service.hpp"
#include "server/app/sample_taps.hpp"

namespace server::app {

struct AppContext;
class Recorder;

/// Turns recorded when the request does not say (`POST /api/rig/rotate` without `revolutions`).
inline constexpr int kDefaultRotationRevolutions = 20;
/// Upper bound of `revolutions`: the 1× lock-in's leakage from asynchronous content falls as 1/N,
/// so beyond ~1000 turns more turns no longer sharpen the 1× figure, only lengthen the run.
inline constexpr int kMaxRotationRevolutions = 1000;
/// Longest recording a rotation run may ask for (loop time): at the loop's 20 kHz the run's
/// 9 float channels are 0.72 MB/s, so 120 s keep one run below ~90 MB of samples. At 150 r/min
/// this allows 300 turns, at 3000 r/min the 1000 of kMaxRotationRevolutions.
inline constexpr double kMaxRotationRecordS = 120.0;

/// Nominal recording time of `revolutions` whole turns at `speed_rpm` (> 0): 60·N/n, s.
double rotation_record_s(double speed_rpm, int revolutions);
/// Loop time the recording may take before the run fails: 1.5× the nominal time plus 1 s. While
/// recording the speed stays within a few percent of the command, so only a rig that slows down
/// (or stops turning) reaches it.
double rotation_record_timeout_s(double speed_rpm, int revolutions);

struct RotationRunSpec {
  std::int64_t run_id = 0;
  std::int64_t run_started_ns = 0;
  double speed_rpm = 0.0;
  int revolutions = kDefaultRotationRevolutions;
  double settle_s = 1.0;
  double timeout_s = 30.0;     ///< loop time from the first sample to the end of settling
  double record_timeout_s = 31.0;  ///< loop time from the start of recording to the last turn (rotation_record_timeout_s)
  double min_clearance_m = 0.3e-3;
  double sample_rate_hz = 20000.0;
  std::uint64_t from_cycle = 0;  ///< samples of earlier cycles (still in the pump's backlog) are ignored
  rt::loop::LevitationFrame frame{};
};

/// Channels of a rotation run, in storage order.
std::vector<db::ChannelSpec> rotation_channel_specs();

class RotationRunTap final : public SampleTap {
 public:
  /// `recorder`: where the run's end goes when the store refuses it (retried); null: said on stderr.
  RotationRunTap(AppContext& ctx, RotationRunSpec spec, Recorder* recorder = nullptr);
  bool on_samples(const rt::telemetry::Sample* samples, std::size_t count) override;
  /// Ends the run early with status `aborted` (any thread; no-op once finished).
  void abort(const std::string& reason);
  bool finished() const;
  std::int64_t run_id() const { return spec_.run_id; }

 private:
  enum class Phase { waiting, settling, recording, done };
  void record_locked(const rt::telemetry::Sample& s);
  void flush_chunk_locked();
  void finish_locked(const std::string& status, const std::string& detail);

  AppContext& ctx_;
  RotationRunSpec spec_;
  Recorder* recorder_ = nullptr;
  mutable std::mutex mutex_;
  Phase phase_ = Phase::waiting;
  double first_time_s_ = -1.0, settle_start_s_ = -1.0, record_start_s_ = -1.0;
  double angle_advanced_rad_ = 0.0, last_angle_rad_ = 0.0, last_time_s_ = 0.0;
  std::uint64_t last_cycle_ = 0;
  std::uint64_t cycles_missed_ = 0;  // loop cycles inside the recording whose samples never reached the tap
  double speed_sum_rad_s_ = 0.0;
  std::int64_t recorded_ = 0;
  std::array<std::complex<double>, 4> sync_sum_{};  // Σ x·e^{−jθ}
  std::complex<double> phasor_sum_{};              // Σ e^{−jθ}
  std::array<double, 4> position_sum_m_{};
  std::array<double, 2> orbit_peak_m_{};
  std::vector<float> chunk_;
  std::size_t chunk_count_ = 0;
  std::int64_t chunk_first_ = 0, chunk_t0_ns_ = 0;
  std::uint64_t chunks_dropped_ = 0;
};

/// The rotation runs of one rig: checks a request before anything is commanded, opens the run and
/// registers its tap, ends it early. Thread-safe.
class RotationRuns {
 public:
  RotationRuns(AppContext& ctx, SampleTaps& taps, double sample_time_s, double min_clearance_m,
               rt::loop::LevitationFrame frame, Recorder* recorder = nullptr);

  /// Throws FieldError naming `speed_rpm` above `max_speed_rpm`, or `revolutions` whose recording
  /// would take longer than kMaxRotationRecordS at that speed (with the most turns that fit).
  static void check(const RotationRequest& request, double max_speed_rpm);

  /// What the run records besides the request.
  struct Context {
    std::string actor;
    std::string rig;                            ///< ctx.config.rig, stored in the run's config
    std::int64_t gain_set_id = 0;               ///< 0: none loaded
    std::optional<std::int64_t> parent_run_id;  ///< the lift-up recording the rotation happens in
    std::uint64_t from_cycle = 0;               ///< the loop cycle of the rotate command
  };
  /// Opens the rotation run for a speed > 0 already commanded (ending any open one first) and
  /// returns its id.
  std::int64_t begin(const RotationRequest& request, const Context& context);
  /// Ends the open run, if any, as `aborted` with `reason`.
  void end(const std::string& reason);

 private:
  AppContext& ctx_;
  SampleTaps& taps_;
  double sample_time_s_;
  double min_clearance_m_;
  rt::loop::LevitationFrame frame_;
  Recorder* recorder_ = nullptr;
  std::mutex mutex_;
  std::shared_ptr<RotationRunTap> open_;
};

}  // namespace server::app
