#!/usr/bin/env bash
# Debian packages from a build: paxsense-server, paxsense-agent and paxsense-tools (an agent-only
# arm64 build, scripts/cross-arm64.sh's build-arm64, gives paxsense-agent for the Pi), stripped,
# their Depends from the binaries' libraries. Install with `apt install ./paxsense-server_*.deb`.
#   scripts/package.sh [BUILD_DIR=build]   → BUILD_DIR/packages/*.deb
set -euo pipefail
cd "$(dirname "$0")/.."
B=$(cd "${1:-build}" && pwd)
[ -f "$B/CMakeCache.txt" ] || { echo "package: $B is not a configured build (run scripts/build.sh first)"; exit 1; }
cmake --build "$B" -j 2
rm -rf "$B/packages"
mkdir -p "$B/packages"
if ! (cd "$B" && cpack -G DEB -B "$B/packages" > "$B/packages/cpack.log" 2>&1); then
  cat "$B/packages/cpack.log"
  echo "package: cpack failed"
  exit 1
fi
rm -f "$B/packages/cpack.log"
rm -rf "$B/packages/_CPack_Packages"
for deb in "$B"/packages/*.deb; do
  echo "package: $deb ($(du -h "$deb" | cut -f1)): $(dpkg-deb -f "$deb" Package Version Architecture | paste -sd' ')"
done
