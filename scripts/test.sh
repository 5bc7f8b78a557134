#!/usr/bin/env bash
# The one command that installs, builds and runs every test (README; .ci/run calls it).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
start=$(date +%s)
ctest --test-dir "${BUILD_DIR:-build}" --output-on-failure --timeout 900
echo "tests: done in $(( $(date +%s) - start )) s"
# The car's build: the agent cross-compiled for arm64, its tests under qemu-aarch64.
if [ "${PAXSENSE_SKIP_ARM64:-0}" != 1 ]; then
  bash scripts/cross-arm64.sh "${BUILD_DIR:-build}-arm64"
fi
