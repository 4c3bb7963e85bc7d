#pragma once
/// @file
/// Counts heap allocations made through the global operator new in this test binary.
/// Link allocation_counter.cpp into exactly one test binary (it replaces operator new/delete).
/// Reusable: a shared test-support folder can take these two files unchanged.
///
///   AllocationCounter counter;            // starts counting
///   ... code under test ...
///   EXPECT_EQ(counter.count(), 0u);

#include <cstddef>

namespace test_support {

/// Total number of operator-new calls in the process so far.
std::size_t allocations_so_far();

class AllocationCounter {
 public:
  AllocationCounter() : start_(allocations_so_far()) {}
  std::size_t count() const { return allocations_so_far() - start_; }

 private:
  std::size_t start_;
};

}  // namespace test_support
