#include "server/app/storage_limits.hpp"

#include <cstdio>

#include "db/storage_budget.hpp"
#include "db/store.hpp"

namespace server::app {

StorageLimits resolve_storage_limits(const cfg::ServerStorageConfig& config, std::optional<std::int64_t> free_bytes,
                                     std::optional<std::int64_t> file_system_bytes, std::int64_t stored_sample_bytes) {
  StorageLimits out;
  if (config.free_floor_bytes) {
    out.free_floor_bytes = *config.free_floor_bytes;
  } else if (file_system_bytes) {
    out.free_floor_bytes = db::default_free_floor_bytes(*file_system_bytes);
  }
  if (config.budget_bytes) {
    out.budget_bytes = config.budget_bytes;
    out.budget_source = "server.json";
  } else if (free_bytes) {
    out.budget_bytes = db::default_budget_bytes(*free_bytes, stored_sample_bytes, out.free_floor_bytes);
    out.budget_source = "default";
  } else {
    out.budget_source = "unlimited";
  }
  return out;
}

StorageLimits apply_storage_limits(const cfg::ServerStorageConfig& config, db::Store& store,
                                   const std::filesystem::path& db_path) {
  const StorageLimits limits =
      resolve_storage_limits(config, db::free_space_bytes(db_path), db::file_system_bytes(db_path),
                             store.storage_status().used_bytes);
  store.set_storage_limits(limits.budget_bytes, limits.free_floor_bytes);
  return limits;
}

std::string format_bytes(std::int64_t bytes) {
  char text[32];
  const auto b = static_cast<double>(bytes);
  if (bytes >= 1'000'000'000) std::snprintf(text, sizeof text, "%.2f GB", b / 1e9);
  else if (bytes >= 1'000'000) std::snprintf(text, sizeof text, "%.1f MB", b / 1e6);
  else if (bytes >= 1000) std::snprintf(text, sizeof text, "%.0f kB", b / 1e3);
  else std::snprintf(text, sizeof text, "%lld B", static_cast<long long>(bytes));
  return text;
}

}  // namespace server::app
