#pragma once
/// @file
/// What an identification run plugs into the loop's excitation hook (rt/loop/rig_loop.hpp, step 5
/// of the cycle): the stepped sine or the orthogonal multisine, behind one interface for the drivers
/// (rt/ident/identification_run.hpp), the server and the tests.
///
/// Both publish `PointRecord`s in the same shape (rt/excite/excitation_run.hpp), readable from the
/// thread that calls `service()` while the run goes on (records [0, published) are final). The
/// stepped sine measures on the cycle; the multisine records on the cycle and does its DFT and
/// amplitude shaping in `service()`, which the drivers call between cycles (virtual time) or polls
/// (wall clock). A session must outlive its run; the drivers unhook it before they return.

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>

#include "rt/excite/multisine.hpp"
#include "rt/excite/multisine_analysis.hpp"
#include "rt/excite/stepped_sine.hpp"
#include "rt/loop/rig_loop.hpp"

namespace rt::ident {

enum class ExcitationMethod : std::uint8_t { stepped_sine = 0, multisine = 1 };
const char* to_string(ExcitationMethod method);

class IdentificationSession : public rt::loop::ExcitationHook {
 public:
  virtual ExcitationMethod method() const noexcept = 0;
  /// Arms the run (off the cycle); the next hooked cycle starts it.
  virtual void start() noexcept = 0;
  /// From any thread: ramps down cleanly, status aborted / requested.
  virtual void request_abort() noexcept = 0;
  virtual excite::RunStatus status() const noexcept = 0;
  virtual excite::AbortReason abort_reason() const noexcept = 0;
  virtual const excite::AbortSnapshot& abort_snapshot() const noexcept = 0;
  virtual std::uint32_t records_published() const noexcept = 0;
  virtual std::uint32_t records_planned() const noexcept = 0;
  virtual const excite::PointRecord& record(std::uint32_t i) const noexcept = 0;
  virtual std::uint64_t samples_elapsed() const noexcept = 0;
  virtual double sample_time_s() const noexcept = 0;
  /// Nominal length of the plan (rig time, without adaptation repeats or back-offs).
  virtual double nominal_duration_s() const noexcept = 0;
  /// Off-cycle work that the excitation left (the multisine's shaping and DFT); cheap when there is none.
  virtual void service() {}
  /// True while the excitation waits, or is about to wait, for `service()` (the multisine's shaped
  /// tables): a wall-clock driver then polls at once instead of after its interval.
  virtual bool awaiting_service() const noexcept { return false; }
  /// The nonlinear distortion level (multisine only; over the blocks analysed so far).
  virtual std::optional<excite::DistortionReport> distortion() const { return std::nullopt; }

  /// Largest |u_c| (current demand with the excitation, A) and |y_c| (m) of every hooked cycle.
  double peak_current_a() const noexcept { return peak_current_a_.load(std::memory_order_relaxed); }
  double peak_displacement_m() const noexcept { return peak_displacement_m_.load(std::memory_order_relaxed); }

 protected:
  template <class Generator>
  void excite_cycle(Generator& generator, const rt::loop::ExcitationContext& context, rt::control::RadialVector& radial_a,
                    double& axial_a) noexcept;
  void note_peaks(const excite::CycleSignals& signals) noexcept;

 private:
  std::atomic<double> peak_current_a_{0.0};
  std::atomic<double> peak_displacement_m_{0.0};
};

class SteppedSineSession final : public IdentificationSession {
 public:
  explicit SteppedSineSession(const excite::SteppedSineSchedule& schedule);
  void add(const rt::loop::ExcitationContext& context, rt::control::RadialVector& radial_a,
           double& axial_a) noexcept override;
  ExcitationMethod method() const noexcept override { return ExcitationMethod::stepped_sine; }
  void start() noexcept override { generator_->start(); }
  void request_abort() noexcept override { generator_->request_abort(); }
  excite::RunStatus status() const noexcept override { return generator_->status(); }
  excite::AbortReason abort_reason() const noexcept override { return generator_->abort_reason(); }
  const excite::AbortSnapshot& abort_snapshot() const noexcept override { return generator_->abort_snapshot(); }
  std::uint32_t records_published() const noexcept override { return generator_->records_published(); }
  std::uint32_t records_planned() const noexcept override;
  const excite::PointRecord& record(std::uint32_t i) const noexcept override { return generator_->record(i); }
  std::uint64_t samples_elapsed() const noexcept override { return generator_->samples_elapsed(); }
  double sample_time_s() const noexcept override { return generator_->schedule().sample_time_s; }
  double nominal_duration_s() const noexcept override { return generator_->schedule().nominal_duration_s(); }
  excite::SteppedSine& generator() { return *generator_; }
  const excite::SteppedSine& generator() const { return *generator_; }

 private:
  std::unique_ptr<excite::SteppedSine> generator_;  // large fixed arrays: on the heap, built off the cycle
};

class MultisineSession final : public IdentificationSession {
 public:
  /// Loads the generator and designs its first tables (off the cycle; allocates the recording).
  explicit MultisineSession(const excite::MultisineSchedule& schedule);
  void add(const rt::loop::ExcitationContext& context, rt::control::RadialVector& radial_a,
           double& axial_a) noexcept override;
  ExcitationMethod method() const noexcept override { return ExcitationMethod::multisine; }
  void start() noexcept override { generator_->start(); }
  void request_abort() noexcept override { generator_->request_abort(); }
  excite::RunStatus status() const noexcept override { return generator_->status(); }
  excite::AbortReason abort_reason() const noexcept override { return generator_->abort_reason(); }
  const excite::AbortSnapshot& abort_snapshot() const noexcept override { return generator_->abort_snapshot(); }
  std::uint32_t records_published() const noexcept override { return analyser_->records_published(); }
  std::uint32_t records_planned() const noexcept override { return analyser_->records_planned(); }
  const excite::PointRecord& record(std::uint32_t i) const noexcept override { return analyser_->record(i); }
  std::uint64_t samples_elapsed() const noexcept override { return generator_->samples_elapsed(); }
  double sample_time_s() const noexcept override { return generator_->schedule().sample_time_s; }
  double nominal_duration_s() const noexcept override { return generator_->schedule().nominal_duration_s(); }
  void service() override { analyser_->service(); }
  bool awaiting_service() const noexcept override {
    return generator_->holding() || generator_->measurements_done() < static_cast<std::uint32_t>(generator_->schedule().shaping_periods);
  }
  std::optional<excite::DistortionReport> distortion() const override { return analyser_->distortion(); }
  excite::Multisine& generator() { return *generator_; }
  const excite::MultisineAnalyser& analyser() const { return *analyser_; }

 private:
  std::unique_ptr<excite::Multisine> generator_;
  std::unique_ptr<excite::MultisineAnalyser> analyser_;
};

}  // namespace rt::ident
