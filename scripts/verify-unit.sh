#!/usr/bin/env bash
# Checks packaging/systemd/paxsense-agent.service and paxsense-server.service with
# systemd-analyze verify, with the binary paths pointed at this build (the units themselves name
# /usr/bin). Any finding fails.
#   scripts/verify-unit.sh BUILD_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=$(cd "${1:-build}" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for unit in paxsense-agent paxsense-server; do
  sed -e "s|/usr/bin/paxsense-agent|$BUILD/agent/paxsense-agent|g" -e "s|/usr/bin/paxsense-server|$BUILD/server/paxsense-server|g" \
    "packaging/systemd/$unit.service" > "$tmp/$unit.service"
  out=$(systemd-analyze verify "$tmp/$unit.service" 2>&1 || true)
  if [ -n "$out" ]; then
    echo "verify-unit: systemd-analyze reports on $unit.service:"
    echo "$out"
    exit 1
  fi
  echo "verify-unit: $unit.service ok"
done
