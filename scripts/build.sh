#!/usr/bin/env bash
# Installs what is needed (scripts/setup.sh) and builds everything into ./build with ccache, -j2.
#   BUILD_DIR (default build), BUILD_TYPE (default RelWithDebInfo), PAXSENSE_BUILD_TESTS (ON)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# Front-end libraries (bundled into build/web) and the browser-test tools, from the npm registry;
# skipped when node_modules is newer than the lock file.
for dir in web tests/js; do
  if [ ! -f "$dir/node_modules/.package-lock.json" ] || [ "$dir/package-lock.json" -nt "$dir/node_modules/.package-lock.json" ]; then
    npm ci --prefix "$dir" --no-audit --no-fund --loglevel=error
  fi
done
BUILD_DIR=${BUILD_DIR:-build}
export CCACHE_DIR=${CCACHE_DIR:-$HOME/.cache/ccache}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-RelWithDebInfo}" \
  -DPAXSENSE_BUILD_TESTS="${PAXSENSE_BUILD_TESTS:-ON}" >/dev/null
start=$(date +%s)
cmake --build "$BUILD_DIR" -j 2
echo "build: done in $(( $(date +%s) - start )) s ($BUILD_DIR)"
