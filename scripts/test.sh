#!/usr/bin/env bash
# Set-up + every test: installs what is missing, builds release and runs all tests (unit,
# integration, browser), then builds the unit tests under ASan + UBSan and runs them.
# BC_REQUIRE_ALL_TESTS=1 (set by .ci/run) makes every test that cannot run here fail instead of
# skip (tests/README.md, "Skips"); either way the number of skipped tests is printed.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
jobs=${JOBS:-$(nproc)}
stage() { echo "=== $1 (at ${SECONDS} s) ==="; }

# run_ctest <build dir> [ctest args]: CTest with its summary, then the skipped tests counted and named.
run_ctest() {
  local dir=$1
  shift
  local log
  log=$(mktemp)
  local rc=0
  (cd "$dir" && ctest --output-on-failure -j "$jobs" --timeout 600 "$@") 2>&1 | tee "$log" || rc=$?
  # CTest lists them after "The following tests did not run:" as "<n> - <name> (Skipped|Disabled)".
  local skipped
  skipped=$(grep -E '^[[:space:]]*[0-9]+ - .* \((Skipped|Disabled)\)$' "$log" || true)
  rm -f "$log"
  echo "skipped tests: $(printf '%s' "$skipped" | grep -c . || true)"
  [ -n "$skipped" ] && printf '%s\n' "$skipped"
  if [ -n "$skipped" ] && [ "${BC_REQUIRE_ALL_TESTS:-}" = 1 ]; then
    echo "BC_REQUIRE_ALL_TESTS=1: a skipped test is a failure"
    rc=1
  fi
  return "$rc"
}

stage "release build"
scripts/build.sh
stage "tests (release)"
run_ctest build/release

stage "sanitizer build (ASan + UBSan, unit tests)"
# -O1 -g1: sanitizers want some optimisation to be fast and line tables for readable reports;
# full -O2 -g would only make this second build slower.
BUILD_DIR=build/asan scripts/build.sh -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DBC_SANITIZE=ON -DBC_UNIT_TESTS_ONLY=ON -DBC_BUILD_BENCHMARKS=OFF
stage "tests (ASan + UBSan)"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 run_ctest build/asan -L unit
echo "=== all tests passed (${SECONDS} s in all) ==="
