#pragma once
/// @file
/// The store's storage budget and free-space floor from server.json's `storage` section, with
/// defaults from the disk at start (docs/storage.md, "Budget and retention").

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "config/loader/server_config.hpp"

namespace db {
class Store;
}

namespace server::app {

struct StorageLimits {
  std::optional<std::int64_t> budget_bytes;  ///< nullopt: unlimited (the free space is unknown)
  std::int64_t free_floor_bytes{0};
  std::string budget_source;                 ///< "server.json", "default" or "unlimited"
};

/// What the configured values leave open, derived from the file system (free and total bytes,
/// nullopt where unknown) and the evictable samples already stored: the floor defaults to
/// db::default_free_floor_bytes, the budget to db::default_budget_bytes.
StorageLimits resolve_storage_limits(const cfg::ServerStorageConfig& config, std::optional<std::int64_t> free_bytes,
                                     std::optional<std::int64_t> file_system_bytes, std::int64_t stored_sample_bytes);

/// Resolves the limits for the database at `db_path` and sets them on `store`.
StorageLimits apply_storage_limits(const cfg::ServerStorageConfig& config, db::Store& store,
                                   const std::filesystem::path& db_path);

/// "1.50 GB", "730 kB", "12 B": for log lines.
std::string format_bytes(std::int64_t bytes);

}  // namespace server::app
