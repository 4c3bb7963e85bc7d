#!/usr/bin/env bash
# Set-up + every test: installs what is missing, builds release and runs all tests (unit,
# integration, browser), then builds the unit tests under ASan + UBSan and runs them.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
jobs=${JOBS:-$(nproc)}
stage() { echo "=== $1 (at ${SECONDS} s) ==="; }

stage "release build"
scripts/build.sh
stage "tests (release)"
(cd build/release && ctest --output-on-failure -j "$jobs" --timeout 600)

stage "sanitizer build (ASan + UBSan, unit tests)"
# -O1 -g1: sanitizers want some optimisation to be fast and line tables for readable reports;
# full -O2 -g would only make this second build slower.
BUILD_DIR=build/asan scripts/build.sh -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DBC_SANITIZE=ON -DBC_UNIT_TESTS_ONLY=ON -DBC_BUILD_BENCHMARKS=OFF
stage "tests (ASan + UBSan)"
(cd build/asan && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --output-on-failure -j "$jobs" -L unit --timeout 600)
echo "=== all tests passed (${SECONDS} s in all) ==="
