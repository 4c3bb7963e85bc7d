#include "db/storage_budget.hpp"

#include <sys/statvfs.h>

#include <algorithm>

namespace db {
namespace {

// Bytes of a record varint-encoded header entry or integer column: at most 9; these rows use
// small integers, so a conservative constant keeps the arithmetic simple.
constexpr std::int64_t kChunkFixedColumnBytes = 48;    // header + id, run_id, 4 integers
constexpr std::int64_t kSummaryFixedColumnBytes = 64;  // header + id, run_id, 7 integers
// One index entry: record header, run_id, second key, rowid, and the leaf cell's pointer and
// length varint. Index pages fill to about 2/3 under random inserts and fully under appends;
// two thirds is the conservative case.
constexpr std::int64_t kIndexEntryBytes = (40 * 3) / 2;

std::optional<struct statvfs> stat_of(const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::path p = path;
  if (!std::filesystem::exists(p, ec)) p = p.parent_path().empty() ? "." : p.parent_path();
  struct statvfs s {};
  if (::statvfs(p.c_str(), &s) != 0) return std::nullopt;
  return s;
}

}  // namespace

std::int64_t row_storage_bytes(std::int64_t payload_bytes, std::int64_t page_size,
                               std::int64_t index_bytes) {
  const std::int64_t usable = page_size;  // no reserved bytes per page
  const std::int64_t max_local = usable - 35;
  const std::int64_t min_local = (usable - 12) * 32 / 255 - 23;
  // Cell on the leaf: 2-byte pointer, rowid and payload-length varints (<= 9 + 9), the local part
  // and, when it spills, the first overflow page's number.
  constexpr std::int64_t kCellOverhead = 2 + 18;
  std::int64_t local = payload_bytes;
  std::int64_t overflow_pages = 0;
  if (payload_bytes > max_local) {
    local = min_local + (payload_bytes - min_local) % (usable - 4);
    if (local > max_local) local = min_local;
    overflow_pages = (payload_bytes - local + (usable - 4) - 1) / (usable - 4);
    local += 4;
  }
  // Cells do not split across leaves: a leaf of rows like this one holds
  // floor((U - 8 header bytes) / cell) of them, and the rest of the page is waste that this row
  // shares with its neighbours.
  const std::int64_t cell = local + kCellOverhead;
  const std::int64_t per_leaf = std::max<std::int64_t>(1, (usable - 8) / cell);
  const std::int64_t leaf_share = (page_size + per_leaf - 1) / per_leaf;
  return leaf_share + overflow_pages * page_size + index_bytes;
}

std::int64_t chunk_storage_bytes(std::int64_t data_bytes, std::int64_t minmax_bytes,
                                 std::int64_t page_size) {
  return row_storage_bytes(data_bytes + minmax_bytes + kChunkFixedColumnBytes, page_size,
                           2 * kIndexEntryBytes);
}

std::int64_t summary_storage_bytes(std::int64_t buckets_bytes, std::int64_t page_size) {
  return row_storage_bytes(buckets_bytes + kSummaryFixedColumnBytes, page_size,
                           2 * kIndexEntryBytes);
}

std::optional<std::int64_t> free_space_bytes(const std::filesystem::path& path) {
  const auto s = stat_of(path);
  if (!s) return std::nullopt;
  return static_cast<std::int64_t>(s->f_bavail) * static_cast<std::int64_t>(s->f_frsize);
}

std::optional<std::int64_t> file_system_bytes(const std::filesystem::path& path) {
  const auto s = stat_of(path);
  if (!s) return std::nullopt;
  return static_cast<std::int64_t>(s->f_blocks) * static_cast<std::int64_t>(s->f_frsize);
}

std::int64_t default_free_floor_bytes(std::int64_t fs_bytes) {
  constexpr std::int64_t kMin = 256ll << 20;
  constexpr std::int64_t kMax = 4ll << 30;
  return std::min<std::int64_t>(std::max<std::int64_t>(0, fs_bytes),
                                std::clamp<std::int64_t>(fs_bytes / 20, kMin, kMax));
}

std::int64_t default_budget_bytes(std::int64_t free_bytes, std::int64_t stored_sample_bytes,
                                  std::int64_t floor_bytes) {
  return std::max<std::int64_t>(0, free_bytes + stored_sample_bytes - floor_bytes) / 2;
}

}  // namespace db
