#pragma once
// The fault matrix as docs/faults.md states it, read from that file: the tests check the rig
// against the document, so the table cannot claim a reaction that no test checks.
//
// The table under the heading "## The matrix" has one row per fault and one column per rig state;
// each cell is one of the reactions the document defines:
//   "counted" | "no effect" | "recorded" | "ridden through" | "torque off" | "trip `cause`"
// A fault's name encodes what to inject ("lost frames, burst of 20", "drive fault: torque_d", ...).
// The faults of the server process ("server killed (SIGKILL) while recording", "disk full") have
// their own reactions ("nothing lost" | "run aborted" | "not recorded" | "run failed"); the server
// process tests (tests/integration/server) check them, so read_matrix returns them apart.
#include <algorithm>
#include <array>
#include <cstdint>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "rt/bus/process_image.hpp"
#include "rt/control/rig_state.hpp"

namespace fault_matrix {

enum class State : std::uint8_t { landed, lifting, levitating, rotating, identifying };
inline constexpr std::array<State, 5> kStates{State::landed, State::lifting, State::levitating, State::rotating,
                                              State::identifying};
inline const char* to_string(State s) {
  switch (s) {
    case State::landed: return "landed";
    case State::lifting: return "lifting";
    case State::levitating: return "levitating";
    case State::rotating: return "rotating";
    case State::identifying: return "identifying";
  }
  return "?";
}

struct Reaction {
  enum class Kind : std::uint8_t { counted, no_effect, recorded, ridden_through, torque_off, trip };
  Kind kind = Kind::no_effect;
  rt::control::TripCause cause = rt::control::TripCause::none;  // for trip
  /// The rotor stays where the state puts it (floating, or resting when landed).
  bool rotor_stays() const { return kind != Kind::trip; }
};

/// What to inject, decoded from the fault's name.
struct Fault {
  enum class Kind : std::uint8_t {
    lost_frames,        // count = burst length in cycles
    short_wkc,          // count = cycles
    slave_leaves_op,    // drive = the drive whose slave leaves OP
    link_down,          // seconds
    drive_fault,        // drive
    overcurrent,        // drive
    host_stall,         // seconds; plant_on_own_time: the plant keeps moving during the stall
  };
  Kind kind = Kind::lost_frames;
  int count = 0;
  double seconds = 0.0;
  rt::bus::DriveIndex drive = rt::bus::DriveIndex::axial;
  bool plant_on_own_time = false;
  /// A fault of the bus itself (checked over veth against ecat-virtual-rig as well as on the twin).
  bool is_bus_fault() const {
    return kind == Kind::lost_frames || kind == Kind::short_wkc || kind == Kind::slave_leaves_op ||
           kind == Kind::link_down;
  }
};

struct Row {
  std::string name;
  Fault fault;
  std::array<Reaction, kStates.size()> cells;
};

/// A row of a fault of the server process: its cells as written (one of kProcessReactions).
struct ProcessRow {
  std::string name;
  std::array<std::string, kStates.size()> cells;
};
inline constexpr std::array<const char*, 2> kProcessFaults{"server killed (SIGKILL) while recording", "disk full"};
inline constexpr std::array<const char*, 4> kProcessReactions{"nothing lost", "run aborted", "not recorded", "run failed"};

namespace detail {
inline std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  const auto e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}
inline std::vector<std::string> cells_of(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  std::getline(in, cell, '|');  // text before the first '|'
  while (std::getline(in, cell, '|')) out.push_back(trim(cell));
  if (!out.empty() && out.back().empty()) out.pop_back();
  return out;
}
inline rt::bus::DriveIndex drive_named(const std::string& name, const std::string& row) {
  for (std::size_t d = 0; d < rt::bus::kDriveCount; ++d) {
    const auto index = static_cast<rt::bus::DriveIndex>(d);
    if (name == rt::bus::to_string(index)) return index;
  }
  throw std::runtime_error("docs/faults.md: row '" + row + "' names no drive (" + name + ")");
}
inline rt::control::TripCause cause_named(const std::string& name, const std::string& cell) {
  for (int c = 0; c <= 11; ++c) {
    const auto cause = static_cast<rt::control::TripCause>(c);
    if (name == rt::control::to_string(cause)) return cause;
  }
  throw std::runtime_error("docs/faults.md: cell '" + cell + "' names no trip cause");
}
inline bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }
inline double number_after(const std::string& s, const std::string& prefix) {
  return std::stod(s.substr(prefix.size()));
}
}  // namespace detail

inline Reaction parse_reaction(const std::string& cell) {
  using K = Reaction::Kind;
  Reaction r;
  if (cell == "counted") r.kind = K::counted;
  else if (cell == "no effect") r.kind = K::no_effect;
  else if (cell == "recorded") r.kind = K::recorded;
  else if (cell == "ridden through") r.kind = K::ridden_through;
  else if (cell == "torque off") r.kind = K::torque_off;
  else if (detail::starts_with(cell, "trip `") && cell.size() > 7 && cell.back() == '`') {
    r.kind = K::trip;
    r.cause = detail::cause_named(cell.substr(6, cell.size() - 7), cell);
  } else {
    throw std::runtime_error("docs/faults.md: unknown reaction '" + cell + "'");
  }
  return r;
}

inline Fault parse_fault(const std::string& name) {
  using detail::number_after;
  using detail::starts_with;
  Fault f;
  if (starts_with(name, "lost frames, burst of ")) {
    f.kind = Fault::Kind::lost_frames;
    f.count = static_cast<int>(number_after(name, "lost frames, burst of "));
  } else if (starts_with(name, "short working counter, ")) {
    f.kind = Fault::Kind::short_wkc;
    f.count = static_cast<int>(number_after(name, "short working counter, "));
  } else if (starts_with(name, "slave leaving OP: ")) {
    f.kind = Fault::Kind::slave_leaves_op;
    f.drive = detail::drive_named(name.substr(std::string("slave leaving OP: ").size()), name);
  } else if (starts_with(name, "link down ")) {
    f.kind = Fault::Kind::link_down;
    f.seconds = number_after(name, "link down ");
  } else if (starts_with(name, "drive fault: ")) {
    f.kind = Fault::Kind::drive_fault;
    f.drive = detail::drive_named(name.substr(std::string("drive fault: ").size()), name);
  } else if (starts_with(name, "overcurrent: ")) {
    f.kind = Fault::Kind::overcurrent;
    f.drive = detail::drive_named(name.substr(std::string("overcurrent: ").size()), name);
  } else if (starts_with(name, "host stall ")) {
    f.kind = Fault::Kind::host_stall;
    f.seconds = number_after(name, "host stall ") * 1e-3;  // "host stall 20 ms, ..."
    f.plant_on_own_time = name.find("plant on its own time") != std::string::npos;
  } else {
    throw std::runtime_error("docs/faults.md: unknown fault '" + name + "'");
  }
  return f;
}

/// Reads the matrix table of docs/faults.md: the loop's rows, and the server process's rows into
/// `process_rows` when given. Throws with the line when the table is malformed.
inline std::vector<Row> read_matrix(const std::string& path, std::vector<ProcessRow>* process_rows = nullptr) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<Row> rows;
  bool in_section = false, in_table = false;
  for (std::string line; std::getline(in, line);) {
    if (detail::starts_with(line, "## ")) {
      if (in_section) break;
      in_section = line == "## The matrix";
      continue;
    }
    if (!in_section) continue;
    if (!detail::starts_with(line, "|")) {
      if (in_table) break;
      continue;
    }
    const auto cells = detail::cells_of(line);
    if (!in_table) {  // header
      in_table = true;
      if (cells.size() != kStates.size() + 1 || cells[0] != "fault")
        throw std::runtime_error("docs/faults.md: matrix header must be | fault | landed | ... |: " + line);
      for (std::size_t s = 0; s < kStates.size(); ++s)
        if (cells[s + 1] != to_string(kStates[s]))
          throw std::runtime_error("docs/faults.md: matrix column " + std::to_string(s + 1) + " must be " +
                                   to_string(kStates[s]));
      continue;
    }
    if (cells.empty() || detail::starts_with(cells[0], "---")) continue;
    if (cells.size() != kStates.size() + 1)
      throw std::runtime_error("docs/faults.md: matrix row with " + std::to_string(cells.size()) + " cells: " + line);
    if (std::find(kProcessFaults.begin(), kProcessFaults.end(), cells[0]) != kProcessFaults.end()) {
      ProcessRow row{cells[0], {}};
      for (std::size_t s = 0; s < kStates.size(); ++s) {
        if (std::find(kProcessReactions.begin(), kProcessReactions.end(), cells[s + 1]) == kProcessReactions.end())
          throw std::runtime_error("docs/faults.md: unknown reaction of the server process '" + cells[s + 1] + "'");
        row.cells[s] = cells[s + 1];
      }
      if (process_rows) process_rows->push_back(row);
      continue;
    }
    Row row;
    row.name = cells[0];
    row.fault = parse_fault(row.name);
    for (std::size_t s = 0; s < kStates.size(); ++s) row.cells[s] = parse_reaction(cells[s + 1]);
    rows.push_back(row);
  }
  if (rows.empty()) throw std::runtime_error("docs/faults.md: no matrix rows under '## The matrix'");
  return rows;
}

}  // namespace fault_matrix
