#!/usr/bin/env bash
# Set-up + main job: installs what is missing, builds, and starts the server on the digital twin at
# http://127.0.0.1:8080 (settings: config/server.json; any option, e.g. --port, is passed through).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
exec build/release/server/bc-server "$@"
