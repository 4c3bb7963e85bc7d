// The store's storage limits from server.json's `storage` section and the disk at start
// (server/app/storage_limits.*): configured values win, the rest follow docs/storage.md's defaults.
#include <gtest/gtest.h>

#include "server/app/storage_limits.hpp"

namespace {

constexpr std::int64_t kGiB = std::int64_t{1} << 30;
constexpr std::int64_t kMiB = std::int64_t{1} << 20;

TEST(StorageLimits, DefaultsComeFromTheDiskAtStart) {
  // 100 GiB file system, 40 GiB free, 2 GiB of samples already stored: the floor is 5 % of the
  // file system (5 GiB, capped at 4 GiB), the budget half of free + stored - floor = 19 GiB.
  const auto l = server::app::resolve_storage_limits({}, 40 * kGiB, 100 * kGiB, 2 * kGiB);
  EXPECT_EQ(l.free_floor_bytes, 4 * kGiB);
  ASSERT_TRUE(l.budget_bytes.has_value());
  EXPECT_EQ(*l.budget_bytes, (40 * kGiB + 2 * kGiB - 4 * kGiB) / 2);
  EXPECT_EQ(l.budget_source, "default");
  // A small disk: the floor is at least 256 MiB; a disk fuller than the floor leaves a budget of 0.
  const auto small = server::app::resolve_storage_limits({}, 100 * kMiB, 2 * kGiB, 0);
  EXPECT_EQ(small.free_floor_bytes, 256 * kMiB);
  EXPECT_EQ(small.budget_bytes, 0);
}

TEST(StorageLimits, ConfiguredValuesWinAndAnUnknownDiskLeavesTheBudgetUnlimited) {
  cfg::ServerStorageConfig c;
  c.budget_bytes = 3'000'000;
  const auto configured = server::app::resolve_storage_limits(c, 40 * kGiB, 100 * kGiB, 0);
  EXPECT_EQ(configured.budget_bytes, 3'000'000);
  EXPECT_EQ(configured.budget_source, "server.json");
  EXPECT_EQ(configured.free_floor_bytes, 4 * kGiB) << "the floor still defaults";
  c.free_floor_bytes = 0;
  EXPECT_EQ(server::app::resolve_storage_limits(c, 40 * kGiB, 100 * kGiB, 0).free_floor_bytes, 0);
  const auto unknown = server::app::resolve_storage_limits({}, std::nullopt, std::nullopt, 0);
  EXPECT_FALSE(unknown.budget_bytes.has_value());
  EXPECT_EQ(unknown.budget_source, "unlimited");
  EXPECT_EQ(unknown.free_floor_bytes, 0);
}

TEST(StorageLimits, BytesAreShownWithTheirUnit) {
  EXPECT_EQ(server::app::format_bytes(12), "12 B");
  EXPECT_EQ(server::app::format_bytes(730'000), "730 kB");
  EXPECT_EQ(server::app::format_bytes(3'000'000), "3.0 MB");
  EXPECT_EQ(server::app::format_bytes(1'500'000'000), "1.50 GB");
}

}  // namespace
