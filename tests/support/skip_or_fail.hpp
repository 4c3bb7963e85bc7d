#pragma once
// A test that this machine cannot run (no namespaces, no mount, a part not built) skips with the
// reason; with BC_REQUIRE_ALL_TESTS=1 (set by .ci/run) the same test fails instead, so coverage
// lost on a refusing machine cannot turn CI green (tests/README.md, "Skips").
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

namespace test_support {
inline bool all_tests_required() {
  const char* v = std::getenv("BC_REQUIRE_ALL_TESTS");
  return v != nullptr && std::string(v) == "1";
}
}  // namespace test_support

/// Skips the current test with `reason` (a string), or fails it under BC_REQUIRE_ALL_TESTS=1.
#define BC_SKIP_OR_FAIL(reason)                                                                   \
  do {                                                                                            \
    const std::string bc_skip_reason_ = (reason);                                                 \
    if (::test_support::all_tests_required())                                                     \
      GTEST_FAIL() << "cannot run here, and BC_REQUIRE_ALL_TESTS=1 forbids skipping: " << bc_skip_reason_; \
    GTEST_SKIP() << bc_skip_reason_;                                                              \
  } while (0)
