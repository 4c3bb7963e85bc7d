#include "rt/ident/excitation_session.hpp"

#include <algorithm>
#include <cmath>

namespace rt::ident {

const char* to_string(ExcitationMethod method) {
  switch (method) {
    case ExcitationMethod::stepped_sine: return "stepped_sine";
    case ExcitationMethod::multisine: return "multisine";
  }
  return "unknown";
}

namespace {

excite::CycleSignals signals_of(const rt::loop::ExcitationContext& ctx, const rt::control::RadialVector& radial_a,
                                double axial_a) noexcept {
  excite::CycleSignals s;
  for (int i = 0; i < 4; ++i) {
    s.position_m[i] = ctx.position_m(i);
    s.current_a[i] = radial_a(i);
  }
  s.position_m[4] = ctx.axial_position_m;
  s.current_a[4] = axial_a;
  return s;
}

void write_back(const excite::CycleSignals& s, rt::control::RadialVector& radial_a, double& axial_a) noexcept {
  for (int i = 0; i < 4; ++i) radial_a(i) = s.current_a[i];
  axial_a = s.current_a[4];
}

}  // namespace

/// One hooked cycle of either generator: the loop's signals in, the excitation added, peaks noted.
template <class Generator>
void IdentificationSession::excite_cycle(Generator& generator, const rt::loop::ExcitationContext& ctx,
                                         rt::control::RadialVector& radial_a, double& axial_a) noexcept {
  excite::CycleSignals s = signals_of(ctx, radial_a, axial_a);
  generator.step(s);
  note_peaks(s);
  write_back(s, radial_a, axial_a);
}

void IdentificationSession::note_peaks(const excite::CycleSignals& s) noexcept {
  double u = peak_current_a_.load(std::memory_order_relaxed), y = peak_displacement_m_.load(std::memory_order_relaxed);
  for (int i = 0; i < 5; ++i) {
    u = std::max(u, std::abs(s.current_a[i]));
    y = std::max(y, std::abs(s.position_m[i]));
  }
  peak_current_a_.store(u, std::memory_order_relaxed);
  peak_displacement_m_.store(y, std::memory_order_relaxed);
}

SteppedSineSession::SteppedSineSession(const excite::SteppedSineSchedule& schedule)
    : generator_(std::make_unique<excite::SteppedSine>()) {
  generator_->load(schedule);
}

std::uint32_t SteppedSineSession::records_planned() const noexcept {
  const auto& s = generator_->schedule();
  return static_cast<std::uint32_t>(s.point_count * s.input_count);
}

void SteppedSineSession::add(const rt::loop::ExcitationContext& ctx, rt::control::RadialVector& radial_a,
                             double& axial_a) noexcept {
  excite_cycle(*generator_, ctx, radial_a, axial_a);
}

MultisineSession::MultisineSession(const excite::MultisineSchedule& schedule)
    : generator_(std::make_unique<excite::Multisine>()) {
  generator_->load(schedule);
  analyser_ = std::make_unique<excite::MultisineAnalyser>(*generator_);
}

void MultisineSession::add(const rt::loop::ExcitationContext& ctx, rt::control::RadialVector& radial_a,
                           double& axial_a) noexcept {
  excite_cycle(*generator_, ctx, radial_a, axial_a);
}

}  // namespace rt::ident
