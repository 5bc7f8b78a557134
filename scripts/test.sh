#!/usr/bin/env bash
# The one command that installs, builds and runs every test (README; .ci/run calls it).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
start=$(date +%s)
ctest --test-dir "${BUILD_DIR:-build}" --output-on-failure --timeout 900
echo "tests: done in $(( $(date +%s) - start )) s"
# The car's build: the agent cross-compiled for arm64, its tests under qemu-aarch64, and its
# package (an arm64 paxsense-agent .deb whose program runs under qemu).
if [ "${PAXSENSE_SKIP_ARM64:-0}" != 1 ]; then
  A="${BUILD_DIR:-build}-arm64"
  bash scripts/cross-arm64.sh "$A"
  bash scripts/package.sh "$A"
  deb=$(ls "$A"/packages/paxsense-agent_*_arm64.deb)
  x=$(mktemp -d)
  dpkg-deb -x "$deb" "$x"
  qemu-aarch64 -L /usr/aarch64-linux-gnu "$x/usr/bin/paxsense-agent" --help >/dev/null || { echo "tests: the arm64 package's agent does not run"; exit 1; }
  rm -rf "$x"
  echo "tests: $deb runs under qemu-aarch64"
fi
