#!/usr/bin/env bash
# Checks every unit in packaging/systemd (the agent, the server, the backup service and its
# timer) with systemd-analyze verify, with the binary paths pointed at this build (the units
# themselves name /usr/bin). Any finding fails.
#   scripts/verify-unit.sh BUILD_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=$(cd "${1:-build}" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for unit in packaging/systemd/*.service packaging/systemd/*.timer; do
  sed -e "s|/usr/bin/paxsense-agent|$BUILD/agent/paxsense-agent|g" -e "s|/usr/bin/paxsense-server|$BUILD/server/paxsense-server|g" \
    "$unit" > "$tmp/$(basename "$unit")"
done
for unit in "$tmp"/*; do
  out=$(cd "$tmp" && systemd-analyze verify "$(basename "$unit")" 2>&1 || true)
  if [ -n "$out" ]; then
    echo "verify-unit: systemd-analyze reports on $(basename "$unit"):"
    echo "$out"
    exit 1
  fi
  echo "verify-unit: $(basename "$unit") ok"
done
