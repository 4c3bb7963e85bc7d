#!/usr/bin/env bash
# Rebuilds tests/support/data/schema_v4/schema_v4.sqlite with the store of the last schema-version-4
# release (commit below): its db/ sources and make_schema_v4_fixture.cpp, compiled directly.
# The content is fixed (schema_v4_content.hpp); only creation times differ between rebuilds.
set -euo pipefail
release=bc7b1ee512221ac4a3532ac848211080396e91a8
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(git -C "$here" rev-parse --show-toplevel)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
git -C "$repo" archive "$release" db | tar -x -C "$work"
g++ -std=c++20 -O1 -I"$work" -I"$here" "$work"/db/*.cpp "$here/make_schema_v4_fixture.cpp" \
  -lsqlite3 -pthread -o "$work/make_fixture"
"$work/make_fixture" "$work/schema_v4.sqlite"
sqlite3 "$work/schema_v4.sqlite" "PRAGMA journal_mode=DELETE; VACUUM;" >/dev/null
cp "$work/schema_v4.sqlite" "$here/schema_v4.sqlite"
echo "fixture: $here/schema_v4.sqlite ($(stat -c %s "$here/schema_v4.sqlite") bytes)"
