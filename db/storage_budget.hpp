#pragma once
/// @file
/// Storage budget arithmetic: what a stored row costs on disk, the default budget, free space.
/// Pure functions (no database), so the server can derive its defaults and tests can check the
/// accounting against SQLite's own page counts (dbstat).

#include <cstdint>
#include <filesystem>
#include <optional>

namespace db {

/// Bytes of disk a row of a rowid table costs when its record (header + columns) has
/// `payload_bytes`: the part SQLite keeps on the b-tree leaf (with the cell's pointer and
/// varints) plus whole overflow pages for the rest, by SQLite's own split rule (btreeInt.h:
/// maxLocal = U-35, minLocal = (U-12)*32/255-23, overflow pages hold U-4 bytes), plus
/// `index_bytes` for the row's index entries.
std::int64_t row_storage_bytes(std::int64_t payload_bytes, std::int64_t page_size,
                               std::int64_t index_bytes);

/// Storage of one sample chunk row (sample_chunks): data and minmax BLOBs and the fixed columns,
/// its two index entries included.
std::int64_t chunk_storage_bytes(std::int64_t data_bytes, std::int64_t minmax_bytes,
                                 std::int64_t page_size);

/// Storage of one summary row (sample_summaries), its two index entries included.
std::int64_t summary_storage_bytes(std::int64_t buckets_bytes, std::int64_t page_size);

/// Free bytes for an unprivileged writer on the file system holding `path` (its directory when
/// the file does not exist yet); nullopt if it cannot be determined.
std::optional<std::int64_t> free_space_bytes(const std::filesystem::path& path);
/// Size of the file system holding `path`; nullopt if unknown.
std::optional<std::int64_t> file_system_bytes(const std::filesystem::path& path);

/// Default free-space floor: 5 % of the file system, at least 256 MiB and at most 4 GiB (never
/// more than the file system).
std::int64_t default_free_floor_bytes(std::int64_t file_system_bytes);

/// Default budget: half of what the samples could have without going below the floor, counting
/// the samples already stored as available (so restarting with a fuller database does not
/// shrink the budget below what is kept, nor grow it each time):
///   budget = max(0, free + stored - floor) / 2.
std::int64_t default_budget_bytes(std::int64_t free_bytes, std::int64_t stored_sample_bytes,
                                  std::int64_t floor_bytes);

}  // namespace db
