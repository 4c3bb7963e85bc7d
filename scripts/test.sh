#!/usr/bin/env bash
# Set-up + every test: installs what is missing, builds release and runs all tests (unit,
# integration, browser), then builds the unit tests under ASan + UBSan and runs them.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
jobs=${JOBS:-$(nproc)}

echo "=== release build ==="
scripts/build.sh
echo "=== tests (release) ==="
(cd build/release && ctest --output-on-failure -j "$jobs" --timeout 600)

echo "=== sanitizer build (ASan + UBSan, unit tests) ==="
cmake -S . -B build/asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBC_SANITIZE=ON -DBC_UNIT_TESTS_ONLY=ON \
  -DBC_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build/asan -j "$jobs"
echo "=== tests (ASan + UBSan) ==="
(cd build/asan && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --output-on-failure -j "$jobs" -L unit --timeout 600)
