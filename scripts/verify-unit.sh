#!/usr/bin/env bash
# Checks packaging/systemd/paxsense-agent.service with systemd-analyze verify, with the
# binary paths pointed at this build (the unit itself names /usr/bin). Any finding fails.
#   scripts/verify-unit.sh BUILD_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=$(cd "${1:-build}" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sed -e "s|/usr/bin/paxsense-agent|$BUILD/agent/paxsense-agent|g" packaging/systemd/paxsense-agent.service > "$tmp/paxsense-agent.service"
out=$(systemd-analyze verify "$tmp/paxsense-agent.service" 2>&1 || true)
if [ -n "$out" ]; then
  echo "verify-unit: systemd-analyze reports:"
  echo "$out"
  exit 1
fi
echo "verify-unit: paxsense-agent.service ok"
