#pragma once
/// @file
/// Counts heap allocations in a test binary, to prove that realtime code allocates nothing.
/// Link the `test_allocation_counter` object library into the test; it replaces the global
/// operator new/delete (normal builds) or hooks ASan's allocator (sanitizer builds, where ASan owns
/// operator new), so every allocation of every thread of the process is counted.
///
///   test_support::AllocationCounter counter;   // starts counting
///   ... code under test ...
///   EXPECT_EQ(counter.count(), 0u);

#include <cstddef>

namespace test_support {

/// Heap allocations in the process since it started.
std::size_t allocations_so_far();

/// Allocations since construction.
class AllocationCounter {
 public:
  AllocationCounter() : start_(allocations_so_far()) {}
  std::size_t count() const { return allocations_so_far() - start_; }

 private:
  std::size_t start_;
};

}  // namespace test_support
