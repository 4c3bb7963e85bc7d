#!/usr/bin/env bash
# Configures and builds the project into build/release (or $BUILD_DIR). Extra args go to cmake.
# Ninja, unity translation units at -O2 off the realtime path, and a precompiled test header keep a
# clean build short on the CI's two cores (docs/build.md has the measurements).
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${BUILD_DIR:-build/release}
jobs=${JOBS:-$(nproc)}
# A build dir made earlier with another generator cannot be reconfigured for Ninja.
if [ -f "$build_dir/CMakeCache.txt" ] && ! grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja$' "$build_dir/CMakeCache.txt"; then
  rm -rf "$build_dir"
fi
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DBC_FAST_BUILD=ON -DBC_PRECOMPILED_HEADERS=ON "$@" >/dev/null
cmake --build "$build_dir" -j "$jobs"
