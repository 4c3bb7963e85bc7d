#include "fault_commands.hpp"

#include <sstream>
#include <vector>

namespace ecat_tools {
namespace {
bool to_unsigned(const std::string& text, std::uint32_t max, std::uint32_t& out) {
  if (text.empty() || text[0] == '-' || text[0] == '+') return false;
  try {
    std::size_t used = 0;
    const unsigned long v = std::stoul(text, &used, 0);
    if (used != text.size() || v > max) return false;
    out = static_cast<std::uint32_t>(v);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}
}  // namespace

std::string parse_fault_command(const std::string& line, FaultCommand& out) {
  std::istringstream in(line);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  if (words.empty()) return "empty command";
  const std::string& verb = words[0];
  FaultCommand c;
  auto number = [&](std::size_t i, std::uint32_t max, std::uint32_t& target, const char* what) -> std::string {
    if (i >= words.size()) return verb + ": missing " + what;
    if (!to_unsigned(words[i], max, target)) return verb + ": " + what + " '" + words[i] + "' is not an integer in 0.." + std::to_string(max);
    return "";
  };
  std::string problem;
  std::size_t expected = 2;
  if (verb == "drop-replies" || verb == "drop-frames" || verb == "short-wkc") {
    c.kind = verb == "drop-replies" ? FaultCommand::Kind::drop_replies
             : verb == "drop-frames" ? FaultCommand::Kind::drop_frames
                                     : FaultCommand::Kind::short_wkc;
    problem = number(1, 1000000, c.count, "frame count");
  } else if (verb == "slave-error") {
    c.kind = FaultCommand::Kind::slave_error;
    problem = number(1, 5, c.target, "slave position");
  } else if (verb == "drive-fault" || verb == "overcurrent") {
    c.kind = verb == "drive-fault" ? FaultCommand::Kind::drive_fault : FaultCommand::Kind::overcurrent;
    problem = number(1, 4, c.target, "drive index");
    if (problem.empty() && c.kind == FaultCommand::Kind::drive_fault && words.size() > 2) {
      std::uint32_t code = 0;
      problem = number(2, 0xFFFF, code, "error code");
      if (problem.empty() && code == 0) problem = verb + ": error code 0 is not a fault";
      c.code = static_cast<std::uint16_t>(code);
      expected = 3;
    }
  } else {
    return "unknown command '" + verb + "'";
  }
  if (!problem.empty()) return problem;
  if (words.size() > expected) return verb + ": unexpected '" + words[expected] + "'";
  out = c;
  return "";
}

}  // namespace ecat_tools
