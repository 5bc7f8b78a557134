#!/usr/bin/env bash
# Cross-builds the agent for arm64 (Raspberry Pi 3/4/5 with a 64-bit OS) and runs its tests
# under qemu-aarch64. Installs what it needs: Debian's crossbuild-essential-arm64, qemu-user and
# the agent's -dev packages for arm64 through multiarch.
#   scripts/cross-arm64.sh [BUILD_DIR=build-arm64]
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build-arm64}
PKGS=(crossbuild-essential-arm64 qemu-user file libboost1.81-dev:arm64 libssl-dev:arm64 libsqlite3-dev:arm64 libfftw3-dev:arm64
      libsystemd-dev:arm64)
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
missing=()
for p in "${PKGS[@]}"; do dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
  echo "cross-arm64: installing ${missing[*]}"
  dpkg --print-foreign-architectures | grep -qx arm64 || $SUDO dpkg --add-architecture arm64
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
export CCACHE_DIR=${CCACHE_DIR:-$HOME/.cache/ccache}
cmake -S . -B "$B" -G Ninja -DCMAKE_TOOLCHAIN_FILE=cmake/toolchain-aarch64.cmake -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DPAXSENSE_AGENT_ONLY=ON >/dev/null
start=$(date +%s)
cmake --build "$B" -j 2
file "$B/agent/paxsense-agent" | grep -q "ARM aarch64" || { echo "cross-arm64: the agent is not an arm64 binary"; exit 1; }
echo "cross-arm64: built in $(( $(date +%s) - start )) s: $(file -b "$B/agent/paxsense-agent" | cut -d, -f1-2)"
qemu-aarch64 -L /usr/aarch64-linux-gnu "$B/agent/paxsense-agent" --help >/dev/null
ctest --test-dir "$B" --output-on-failure --timeout 600
