#pragma once
/// @file
/// config/server.json → ServerConfig (bc-server's settings). Every error names the key and value.
/// Relative paths are taken relative to the process's working directory (the repository root when
/// started as documented in docs/server.md).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace cfg {

struct ServerTokenConfig {
  std::string name;
  std::string role;   ///< "viewer" | "operator"
  std::string token;  ///< plaintext in the config file; only its SHA-256 is stored in the db
};

/// `storage` in server.json: the store's budget for evictable samples and the free space kept on
/// the database's file system (docs/storage.md, "Budget and retention"). Unset: derived at start.
struct ServerStorageConfig {
  std::optional<std::int64_t> budget_bytes;      ///< default: db::default_budget_bytes
  std::optional<std::int64_t> free_floor_bytes;  ///< default: db::default_free_floor_bytes
};

struct ServerConfig {
  std::string bind_address = "127.0.0.1";
  unsigned short port = 8080;
  std::string db_path = "var/bc.sqlite";
  std::string config_dir = "config";
  std::string web_dir = "web";
  std::string rig = "sim";            ///< "sim" or "ethercat:<ifname>"
  /// Clock of the simulated rig: "wall" (50 µs deadlines, realtime settings) or "virtual" (the twin
  /// in virtual time as fast as the CPU allows: for tests on loaded machines, where the wall clock
  /// overruns and the supervisor trips).
  std::string rig_clock = "wall";
  int io_threads = 2;
  double control_lease_s = 60.0;
  std::size_t body_limit_bytes = 1 << 20;
  std::size_t ws_send_queue_bytes = 4 << 20;
  /// Highest rotation speed POST /api/rig/rotate accepts during commissioning. Rotation tests run
  /// far below the machine's nominal 30 000 r/min (Table 1); the paper's are at 150 and 300 r/min.
  double max_speed_rpm = 3000.0;
  /// A design or step IV simulation running longer than this is stopped and answered 504: bounds
  /// how long one request can hold the single job worker (the 5 s step IV on the design model at
  /// the lowest sample time takes ≈ 6 s on the loaded 2-core development machine).
  double job_time_limit_s = 60.0;
  /// Threads of the read pool (heavy reads: sample ranges, exports, long lists). Each read holds
  /// up to ≈ 60 MB (a .mat window of 500 000 samples), so this bounds their memory too.
  int read_threads = 2;
  std::vector<std::string> allowed_origins;
  std::vector<ServerTokenConfig> tokens;
  ServerStorageConfig storage;
};

/// Thrown for a bad server config; `key()` names the offending key.
class ServerConfigError : public std::runtime_error {
 public:
  ServerConfigError(std::string key, const std::string& message)
      : std::runtime_error(message), key_(std::move(key)) {}
  const std::string& key() const noexcept { return key_; }

 private:
  std::string key_;
};

/// Parses and validates (unknown keys are errors, so typos do not pass silently).
ServerConfig parse_server_config(const nlohmann::json& document);
ServerConfig load_server_config(const std::filesystem::path& file);

/// Validates a rig selector: "sim" or "ethercat:<ifname>". Throws ServerConfigError("rig", ...).
void validate_rig_selector(const std::string& rig);

}  // namespace cfg
