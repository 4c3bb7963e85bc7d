#pragma once
/// @file
/// What the services share: config, store, stream hub, job pool, auth, the rig (when present).

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "config/loader/server_config.hpp"

namespace db {
class Store;
}
namespace server::auth {
class Authenticator;
}
namespace server::stream {
class StreamHub;
}
namespace server::jobs {
class JobPool;
}

namespace server::app {

class RigService;
class IdentificationAnnouncer;

inline constexpr const char* kSoftwareVersion = "0.1.0";

/// A configuration file of this start: its role ("server": the settings file; "machine": machine.json,
/// which seeds the first model version of an empty store; "rig": rig-sim.json or ethercat.json),
/// its path, its size and the SHA-256 (lower-case hex) of its bytes when the server started.
struct ConfigFileDigest {
  std::string role;
  std::string path;
  std::int64_t bytes = 0;
  std::string sha256;
};

struct AppContext {
  cfg::ServerConfig config;
  auth::Authenticator* auth = nullptr;
  db::Store* store = nullptr;
  stream::StreamHub* hub = nullptr;
  jobs::JobPool* jobs = nullptr;   ///< designs, simulations (recorded, cancellable, time-limited)
  jobs::JobPool* reads = nullptr;  ///< heavy reads off the I/O threads (Execution::read)
  RigService* rig = nullptr;  ///< null when no rig is running (rig endpoints answer 503)
  /// How identification jobs reach clients (the API layer's stream messages); required by a rig.
  IdentificationAnnouncer* identification_announcer = nullptr;
  std::vector<ConfigFileDigest> config_files;  ///< filled at start (record_config_file)
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();

  /// Logs an event in the store and broadcasts it to stream clients. Never throws (a failure to
  /// log is reported on stderr and does not undo the action it describes).
  void log_event(const std::string& kind, const std::string& actor, const nlohmann::json& details,
                 std::optional<std::int64_t> run_id = std::nullopt) const;
};

/// The stream message of an event: `{"op": "event", "event": {kind, actor, details, time[, run_id]}}`.
nlohmann::json event_message(const std::string& kind, const std::string& actor, const nlohmann::json& details,
                             std::optional<std::int64_t> run_id, std::int64_t t_ns);

/// The running rig; throws Unavailable naming the configured rig when none could be started.
RigService& running_rig(const AppContext& ctx);

/// Current time, ns since the Unix epoch.
std::int64_t now_ns();
/// ISO 8601 UTC text of a time in ns since the epoch ("2026-12-11T23:40:00.123Z").
std::string iso_time(std::int64_t ns);

}  // namespace server::app
