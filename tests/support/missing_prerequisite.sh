#!/bin/sh
# Registered in place of a test whose prerequisite ($1) this machine lacks: the test skips (exit 77,
# shown in CTest's summary), or fails under BC_REQUIRE_ALL_TESTS=1 (.ci/run).
echo "cannot run: $1"
if [ "${BC_REQUIRE_ALL_TESTS:-}" = 1 ]; then
  echo "BC_REQUIRE_ALL_TESTS=1 forbids skipping"
  exit 1
fi
exit 77
