#!/usr/bin/env bash
# Set-up + main job: installs what is missing, builds, and starts the server on the digital twin
# at http://127.0.0.1:8080. Until the server lands, the main job is the commission CLI.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
if [ -x build/release/server/bc-server ]; then
  exec build/release/server/bc-server --config config --db "${BC_DB:-var/commissioning.db}" "$@"
else
  exec build/release/tools/commission/commission --config config --step model "$@"
fi
