#!/usr/bin/env bash
# Installs every build, run and test dependency on Debian 12 (run as root). Idempotent and quick
# when everything is already present: apt-get runs only for packages that are missing.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config gfortran
  libeigen3-dev nlohmann-json3-dev libsqlite3-dev sqlite3
  libboost1.81-dev libgtest-dev libgmock-dev libbenchmark-dev
  libslicot-dev liblapack-dev libblas-dev libmatio-dev libssl-dev
  libzstd-dev
  rt-tests wrk iproute2 curl python3 nodejs npm chromium
  tshark tcpdump
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# node/npm may come from outside Debian on some images; accept working binaries.
if command -v node >/dev/null && command -v npm >/dev/null; then
  missing=("${missing[@]/nodejs}"); missing=("${missing[@]/npm}")
fi
filtered=()
for p in "${missing[@]}"; do [ -n "$p" ] && filtered+=("$p"); done
if [ ${#filtered[@]} -gt 0 ]; then
  echo "install-deps: installing ${filtered[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${filtered[@]}"
fi

if [ -f web/package-lock.json ]; then
  if [ ! -d web/node_modules ] || [ web/package-lock.json -nt web/node_modules/.package-lock.json ]; then
    (cd web && npm ci --no-audit --no-fund)
  fi
  if grep -q '"build"' web/package.json; then (cd web && npm run build --silent); fi
fi
