#pragma once
/// @file
/// What every excitation method (stepped sine, multisine) publishes: the inputs it excites, its run
/// status, where it stopped, and its finished points in one shape, so that the FRF estimate, the
/// server's storage and the UI treat both alike.

#include <array>
#include <complex>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "rt/excite/lock_in.hpp"

namespace rt::excite {

/// The current demand the excitation is superposed on (radial xy inputs D then ND, then axial).
enum class ExcitationInput : std::uint8_t { x_d = 0, y_d = 1, x_nd = 2, y_nd = 3, axial = 4 };
inline constexpr int kInputCount = 5;
inline constexpr int kRadialInputCount = 4;
/// Channel names, indexed by ExcitationInput: the sensor an input excites, and its current demand.
inline constexpr const char* kPositionChannelName[kInputCount] = {"x_D", "y_D", "x_ND", "y_ND", "z"};
inline constexpr const char* kCurrentChannelName[kInputCount] = {"i_x_D", "i_y_D", "i_x_ND", "i_y_ND", "i_z"};
/// The one name of each input, also the name of the sensor channel it excites (the same in the
/// API, the stored runs and every message): "x_D", "y_D", "x_ND", "y_ND", "z".
const char* to_string(ExcitationInput input);
/// The input of that name; std::nullopt for any other text.
std::optional<ExcitationInput> input_from_name(std::string_view name);

/// One finished experiment at one frequency: a stepped-sine point of one input, or one line of one
/// orthogonal multisine block.
struct PointRecord {
  ExcitationInput input = ExcitationInput::x_d;  ///< the excited input (multisine: the block's input label, block mod 4)
  std::uint16_t point_index = 0;        ///< frequency point (multisine: line) index
  /// The experiment at this frequency: the stepped sine's input index, the multisine's block index.
  /// The FRF estimate keeps one record per (frequency, experiment), the later one.
  std::uint8_t experiment = 0;
  double frequency_hz = 0.0;
  double amplitude_a = 0.0;             ///< excitation amplitude used for the accepted measurement
  std::uint8_t adaptations = 0;         ///< amplitude re-measurements (multisine: shaping periods)
  std::uint8_t backoffs = 0;            ///< guard back-offs (amplitude halved near the envelope)
  bool amplitude_limited = false;       ///< clipped by min/max amplitude, the current cap or the guard
  double peak_displacement_m = 0.0;     ///< max |y_c| seen during the measurement
  double peak_current_a = 0.0;          ///< max |u_c| seen during the measurement
  /// Generator samples elapsed when the point was measured: its end on the run's own clock, so
  /// a reader polling at any rate knows exactly how long each point took (the time-left estimate).
  std::uint64_t end_sample = 0;
  /// First-harmonic coefficients of every channel (the lock-in convention X = (2/N)Σx·e^{−jθ});
  /// `ch_excitation` is the excitation of `input`.
  LockInResult lock_in;
  /// The excitation on each radial input in this experiment, same convention (A): the stepped sine
  /// excites only its own input, the multisine all four with the block's signs.
  std::array<std::complex<double>, kRadialInputCount> excitation{};
};

enum class RunStatus : std::uint8_t { idle = 0, running = 1, completed = 2, aborted = 3 };
enum class AbortReason : std::uint8_t { none = 0, displacement_envelope = 1, current_envelope = 2, requested = 3 };
const char* to_string(RunStatus status);
const char* to_string(AbortReason reason);

/// Where a run left its envelope (or was asked to stop): what the operator needs to choose a lower
/// target, a higher limit, or a band that avoids the trouble.
struct AbortSnapshot {
  ExcitationInput input = ExcitationInput::x_d;
  std::uint16_t point_index = 0;
  double frequency_hz = 0.0;
  std::int16_t block = -1;              ///< the multisine's block (−1: a stepped-sine point)
  const char* phase = "";               ///< ramp, settle, measure, ramp between inputs
  const char* channel = "";             ///< the sensor or current channel that left the envelope ("" if requested)
  double value = 0.0;                   ///< its value in that cycle (m or A)
  double limit = 0.0;                   ///< the envelope it left (m or A)
  double amplitude_a = 0.0;             ///< excitation amplitude in that cycle (multisine: the table scale)
  std::uint64_t sample = 0;             ///< generator samples elapsed
};
/// One line, e.g. "i_y_D 8.03 A > 8 A at x_ND 612.4 Hz (point 9) during settle, excitation 0.41 A"
/// or "y_D 61.2 um > 60 um in multisine block 3 during measure, excitation scale 0.5".
std::string describe(const AbortSnapshot& at, AbortReason reason);

}  // namespace rt::excite
