#pragma once
/// @file
/// One realtime cycle of the rig, in the order of DESIGN.md:
///
///   1. read     `bus.exchange(outputs staged last cycle, inputs)` (the write of cycle k−1 and the read of k)
///   2. supervise `Supervisor::check` → trip (currents off) with cause and cycle recorded
///   3. sequence `Sequencer::update` → reference, automatic transitions, lift timeout
///   4. control  radial state feedback + estimator + integral (predictor form: the output is for the next
///               exchange), axial PID, D-end torque-drive speed PI while rotating
///   5. excite   `ExcitationHook::add` while identifying (the insertion point for the stepped sine)
///   6. write    per-end current limit, xy → dq with the (one-cycle predicted) rotor angle, CiA 402
///               controlwords; staged for the next exchange
///   7. publish  telemetry sample → SPSC ring (dropped and counted when full), pre-trigger recorder,
///               state snapshot atomics
///   8. commands a requested trip first (its own atomic, never behind a queued command), then up to
///               `commands_per_cycle` commands popped and applied at this cycle boundary
///
/// then `bus.advance_virtual_time(T_s)` (steps a simulated rig; no-op on hardware).
/// The cycle allocates nothing, takes no lock, logs nothing and makes no syscall of its own.
/// `RigLoop` is single-threaded: `cycle` runs on the loop thread; the rings and `snapshot()` are the only
/// things other threads touch.

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>

#include "rt/bus/bus.hpp"
#include "rt/control/axial_pid.hpp"
#include "rt/control/radial_controller.hpp"
#include "rt/control/sequencer.hpp"
#include "rt/control/supervisor.hpp"
#include "rt/loop/commands.hpp"
#include "rt/loop/cycle_clock.hpp"
#include "rt/loop/frame_transform.hpp"
#include "rt/loop/speed_estimator.hpp"
#include "rt/telemetry/pretrigger_recorder.hpp"
#include "rt/telemetry/sample.hpp"
#include "rt/telemetry/spsc_ring.hpp"

namespace rt::loop {

/// Whether missed deadlines (overruns) may trip the rig.
enum class OverrunPolicy : std::uint8_t {
  /// Trip where the plant runs on its own time (rt::bus::PlantTime::continuous: hardware, where a
  /// missed deadline is time without control); count and show them but never trip where the plant
  /// advances one cycle per exchange (`per_exchange`: the twin, where a late cycle changes nothing
  /// physical and a busy desktop must not end an experiment).
  by_plant_time = 0,
  trip = 1,        ///< always apply the supervisor's overrun rules
  count_only = 2,  ///< never trip on overruns
};
const char* to_string(OverrunPolicy policy);

/// Everything the loop needs besides the gain sets. Defaults follow config/machine.json and the twin.
struct LoopConfig {
  double sample_time_s = 50e-6;
  control::SupervisorConfig supervisor{};
  OverrunPolicy overrun_policy = OverrunPolicy::by_plant_time;
  control::SequencerConfig sequencer{};
  LevitationFrame frame{};                 ///< xy ↔ dq convention of the levitation drives
  double radial_current_limit_a = 10.0;    ///< per-end |i_dq| limit of the levitation drives
  double axial_current_limit_a = 10.0;
  double axial_reference_m = 0.0;
  double contact_fraction = 0.9;           ///< backup contact when |(x, y)| at a sensor ≥ fraction·clearance
  double contact_release_fraction = 0.8;   ///< contact ends below this fraction (hysteresis)
  // D-end torque drive speed loop: i_q = k_p·e + k_i·∫e, e = ω_ref,ramped − ω. Defaults for the
  // twin's torque constant 1.5·p·ψ_pm = 0.09 N·m/A and J_p = 7.5e-3 kg·m²: k_p·K_t/J_p ≈ 18 rad/s
  // speed bandwidth, PI zero at 4 rad/s; 50 rad/s² needs J_p·a/K_t ≈ 4.2 A.
  double speed_kp_a_per_rad_s = 1.5;
  double speed_ki_a_per_rad = 6.0;
  double speed_filter_s = 0.002;           ///< first-order filter of the encoder speed
  double speed_accel_rad_s2 = 50.0;        ///< ramp rate of the speed reference
  double torque_current_limit_a = 10.0;
  double sync_settle_fraction = 0.03;      ///< 1× lock-in accumulates only when |ω − ω_ref| < this·ω_ref
  // rings
  std::size_t telemetry_capacity = 32768;  ///< samples (1.6 s at 20 kHz)
  std::size_t command_capacity = 16;
  std::size_t event_capacity = 256;
  std::size_t pretrigger_samples = 6000;   ///< 300 ms
  std::size_t posttrigger_samples = 2000;  ///< 100 ms
  std::size_t capture_slots = 3;
  int commands_per_cycle = 2;
};

/// Inputs the excitation sees each identifying cycle.
struct ExcitationContext {
  std::uint64_t cycle = 0;
  double time_s = 0.0;
  control::RadialVector position_m = control::RadialVector::Zero();
  double axial_position_m = 0.0;
  control::RadialVector current_ref_a = control::RadialVector::Zero();  ///< controller output (xy), A
};

/// The insertion point for identification (stepped sine etc., a later issue). Called on the loop
/// thread while identifying; must be realtime safe. Adds to the xy current demand (A) in place.
class ExcitationHook {
 public:
  virtual ~ExcitationHook() = default;
  virtual void add(const ExcitationContext& context, control::RadialVector& radial_a, double& axial_a) noexcept = 0;
};

/// Synchronous (1×) response from the lock-in on the encoder angle: X₁ = (2/N) Σ p·e^{−jθ} over whole
/// revolutions at steady speed, per sensor channel.
struct SyncOrbit {
  std::array<double, 4> amplitude_m{};  ///< |X₁| of x_D, y_D, x_ND, y_ND
  std::array<double, 2> radius_m{};     ///< per end √((|X₁|² + |Y₁|²)/2) (the radius for a circular orbit)
  std::uint32_t revolutions = 0;        ///< revolutions averaged
};

/// What other threads can read at any time.
struct RuntimeSnapshot {
  control::RigState state = control::RigState::landed;
  std::uint32_t gain_set_id = 0;
  std::uint64_t cycles = 0;
  double time_s = 0.0;
  std::uint64_t overruns = 0;
  std::uint64_t late_wakeups = 0;
  std::int64_t max_wake_latency_ns = 0;
  std::uint64_t dropped_telemetry = 0;
  std::uint64_t trips = 0;
  std::uint64_t touchdowns = 0;
  std::uint64_t captures = 0;
  control::TripCause last_trip_cause = control::TripCause::none;
  std::uint64_t last_trip_cycle = 0;
  std::uint8_t last_trip_drive = bus::kNoDrive;  ///< rt::bus::DriveIndex of a drive_fault / overcurrent / drive_lost trip
  double speed_rad_s = 0.0;
  SyncOrbit sync{};
  /// Error code (0x603F) of each drive now in fault, 0 for the others (rt::bus::DriveIndex order).
  std::array<std::uint16_t, bus::kDriveCount> drive_error_codes{};
  bool coasting = false;       ///< rotating without torque (the torque drive faulted): coasting down
  bool overruns_trip = true;   ///< the resolved OverrunPolicy: overruns can trip this rig
};

class RigLoop {
 public:
  RigLoop(const LoopConfig& config, bus::Bus& bus);
  RigLoop(const RigLoop&) = delete;
  RigLoop& operator=(const RigLoop&) = delete;

  /// Off-cycle setup before the loop runs (not thread-safe once running: use a load_gains command).
  control::GainCheck load_initial_gains(const control::RadialGainSet& radial, const control::AxialPidGains& axial,
                                        std::uint32_t gain_set_id);
  /// Sets the identification hook (nullptr = none). Thread-safe (atomic pointer).
  void set_excitation(ExcitationHook* hook) { excitation_.store(hook, std::memory_order_release); }

  /// One cycle (see file comment).
  void cycle(const CycleTiming& timing);

  // Rings: commands in (producer = caller side), results/events/telemetry out (consumer = caller side).
  telemetry::SpscRing<Command>& commands() { return commands_; }
  telemetry::SpscRing<CommandResult>& results() { return results_; }
  telemetry::SpscRing<Event>& events() { return events_; }
  telemetry::SpscRing<telemetry::Sample>& telemetry() { return telemetry_; }
  telemetry::PretriggerRecorder& recorder() { return recorder_; }

  /// Asks for a commanded trip at the next cycle boundary (any thread, any number of callers; a
  /// lock-free counter beside the command ring, so a trip never waits for a queued command).
  /// Returns the request's number: the trip is applied once `trips_applied() >= number`.
  std::uint64_t request_trip() { return trip_requests_.fetch_add(1, std::memory_order_acq_rel) + 1; }
  std::uint64_t trips_applied() const { return trips_applied_.load(std::memory_order_acquire); }
  /// A requested trip is not applied yet.
  bool trip_pending() const {
    return trip_requests_.load(std::memory_order_acquire) > trips_applied_.load(std::memory_order_acquire);
  }
  /// Cycle at whose end the latest requested trip was applied.
  std::uint64_t trip_applied_cycle() const { return trip_applied_cycle_.load(std::memory_order_acquire); }

  /// The claim of a withdrawable command (Command::withdrawable): its sender offers the sequence
  /// here before pushing it; the loop applies it only if it exchanges the offer for 0 first, the
  /// sender withdraws it by doing the same. Exactly one of the two wins.
  std::atomic<std::uint64_t>& command_offer() { return command_offer_; }

  RuntimeSnapshot snapshot() const;

  /// The overrun policy resolved for this bus (true: overruns can trip).
  bool overruns_trip() const { return overruns_trip_; }
  /// Whose clock the rig's plant runs on (the bus's).
  bus::PlantTime plant_time() const { return bus_.plant_time(); }

  // Loop-thread views (tests, step IV runner).
  control::RigState state() const { return sequencer_.state(); }
  const telemetry::Sample& last_sample() const { return sample_; }
  const control::RadialController& radial_controller() const { return radial_; }
  const LoopConfig& config() const { return config_; }

 private:
  void decode_inputs();
  void track_drive_faults();
  void trip(control::TripCause cause, std::uint64_t cycle, std::uint8_t drive = bus::kNoDrive);
  void apply_command(const Command& c, std::uint64_t cycle);
  const char* apply_reset();
  /// Loads a command's radial (+ axial) gains; the reason when refused (nothing changed then).
  const char* load_gains(const Command& c, control::RigState before);
  void push_event(EventKind kind, control::RigState previous, control::TripCause cause,
                  std::uint8_t drive = bus::kNoDrive, std::uint16_t error_code = 0);
  void update_sync(double angle_rad);
  std::uint16_t controlword_for(std::size_t drive, bool want_enabled) const;
  bool drive_enabled(std::size_t drive) const;
  bool drive_faulted(std::size_t drive) const { return fault_code_[drive] != 0 || fault_bit_[drive]; }
  bool any_drive_faulted() const;
  /// A drive's statusword and error code as one word (a fault changes only with them).
  std::uint32_t drive_words(std::size_t d) const {
    return static_cast<std::uint32_t>(inputs_.drives[d].statusword) |
           static_cast<std::uint32_t>(inputs_.drives[d].error_code) << 16;
  }
  bool drive_words_changed() const {
    std::uint32_t changed = 0;
    for (std::size_t d = 0; d < bus::kDriveCount; ++d) changed |= drive_words(d) ^ seen_words_[d];
    return changed != 0;
  }
  bool carrying_drive_faulted() const;

  LoopConfig config_;
  bus::Bus& bus_;
  control::RadialController radial_;
  control::AxialPid axial_;
  bool axial_loaded_ = false;
  control::Sequencer sequencer_;
  control::Supervisor supervisor_;
  bool overruns_trip_ = true;

  bus::ProcessOutputs outputs_{};
  bus::ProcessInputs inputs_{};
  bus::BusStatus bus_status_ = bus::BusStatus::ok;
  bool inputs_fresh_ = false;  // this cycle's exchange delivered new inputs (status ok)
  std::array<std::uint16_t, bus::kDriveCount> fault_code_{};  // last known error code per drive
  std::array<bool, bus::kDriveCount> fault_bit_{};            // last known fault state per drive
  std::array<std::uint32_t, bus::kDriveCount> seen_words_{};  // statusword | error code fault_* were judged on

  // decoded inputs
  control::RadialVector y_m_ = control::RadialVector::Zero();
  double z_m_ = 0.0;
  double angle_rad_ = 0.0;
  double prev_angle_rad_ = 0.0;
  bool have_angle_ = false;
  SpeedEstimator speed_estimator_;
  double speed_rad_s_ = 0.0;
  std::array<DqPair, 2> meas_dq_{};
  double axial_meas_a_ = 0.0;
  std::array<double, bus::kDriveCount> current_mag_a_{};

  // control state
  control::RadialVector sent_u_ = control::RadialVector::Zero();  // xy current in effect this cycle
  double sent_axial_a_ = 0.0;
  bool controllers_running_ = false;
  double speed_ref_ramped_rad_s_ = 0.0;
  double speed_integral_a_ = 0.0;
  double torque_q_a_ = 0.0;
  bool in_contact_ = false;
  bool contact_known_ = false;
  int fault_reset_cycles_ = 0;
  bool gain_switch_flag_ = false;

  // 1× lock-in
  std::array<double, 4> sync_re_rev_{}, sync_im_rev_{};
  std::array<double, 4> sync_re_total_{}, sync_im_total_{};
  std::uint64_t sync_samples_rev_ = 0, sync_samples_total_ = 0;
  std::uint32_t sync_revs_ = 0;
  bool sync_rev_valid_ = false;
  SyncOrbit sync_{};

  telemetry::Sample sample_{};
  telemetry::SpscRing<Command> commands_;
  telemetry::SpscRing<CommandResult> results_;
  telemetry::SpscRing<Event> events_;
  telemetry::SpscRing<telemetry::Sample> telemetry_;
  telemetry::PretriggerRecorder recorder_;
  std::atomic<ExcitationHook*> excitation_{nullptr};
  std::atomic<std::uint64_t> trip_requests_{0};
  std::atomic<std::uint64_t> trips_applied_{0};
  std::atomic<std::uint64_t> trip_applied_cycle_{0};
  std::atomic<std::uint64_t> command_offer_{0};

  // snapshot (written by the loop thread, read anywhere)
  std::atomic<std::uint8_t> a_state_{0};
  std::atomic<std::uint32_t> a_gain_set_id_{0};
  std::atomic<std::uint64_t> a_cycles_{0};
  std::atomic<double> a_time_s_{0.0};
  std::atomic<std::uint64_t> a_overruns_{0};
  std::atomic<std::uint64_t> a_late_{0};
  std::atomic<std::int64_t> a_max_latency_ns_{0};
  std::atomic<std::uint64_t> a_trips_{0};
  std::atomic<std::uint64_t> a_touchdowns_{0};
  std::atomic<std::uint8_t> a_last_cause_{0};
  std::atomic<std::uint64_t> a_last_trip_cycle_{0};
  std::atomic<std::uint8_t> a_last_trip_drive_{bus::kNoDrive};
  std::array<std::atomic<std::uint16_t>, bus::kDriveCount> a_drive_error_codes_{};
  std::atomic<bool> a_coasting_{false};
  std::atomic<double> a_speed_{0.0};
  std::array<std::atomic<double>, 4> a_sync_amp_{};
  std::array<std::atomic<double>, 2> a_sync_radius_{};
  std::atomic<std::uint32_t> a_sync_revs_{0};
};

}  // namespace rt::loop
