#include "rt/excite/excitation_run.hpp"

#include <iomanip>
#include <sstream>

namespace rt::excite {

const char* to_string(ExcitationInput input) {
  const auto i = static_cast<int>(input);
  return i < kInputCount ? kPositionChannelName[i] : "unknown";
}

std::optional<ExcitationInput> input_from_name(std::string_view name) {
  for (int i = 0; i < kInputCount; ++i)
    if (name == kPositionChannelName[i]) return static_cast<ExcitationInput>(i);
  return std::nullopt;
}

const char* to_string(RunStatus status) {
  switch (status) {
    case RunStatus::idle: return "idle";
    case RunStatus::running: return "running";
    case RunStatus::completed: return "completed";
    case RunStatus::aborted: return "aborted";
  }
  return "unknown";
}

const char* to_string(AbortReason reason) {
  switch (reason) {
    case AbortReason::none: return "none";
    case AbortReason::displacement_envelope: return "displacement envelope left";
    case AbortReason::current_envelope: return "current envelope left";
    case AbortReason::requested: return "abort requested";
  }
  return "unknown";
}

std::string describe(const AbortSnapshot& at, AbortReason reason) {
  std::ostringstream os;
  os.precision(3);
  if (reason == AbortReason::displacement_envelope)
    os << at.channel << ' ' << at.value * 1e6 << " um > " << at.limit * 1e6 << " um";
  else if (reason == AbortReason::current_envelope)
    os << at.channel << ' ' << at.value << " A > " << at.limit << " A";
  else
    os << to_string(reason);
  if (at.block >= 0) {
    os << " in multisine block " << at.block + 1 << " during " << at.phase << ", excitation scale " << at.amplitude_a;
    return os.str();
  }
  os << " at " << to_string(at.input) << ' ' << std::fixed << std::setprecision(1) << at.frequency_hz << " Hz (point "
     << at.point_index + 1 << ") during " << at.phase << ", excitation " << std::setprecision(3) << at.amplitude_a << " A";
  return os.str();
}

}  // namespace rt::excite
