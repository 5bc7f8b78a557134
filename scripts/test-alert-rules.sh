#!/usr/bin/env bash
# Checks the Prometheus alerting rules (packaging/prometheus/paxsense-alerts.yml):
#   1. promtool check rules (syntax, PromQL, templates);
#   2. promtool test rules tests/packaging/paxsense-alerts.test.yml (each alert fires on the
#      series it is meant for, at the time it should, with its annotations, and not before);
#   3. every paxsense_* and process_* metric the rules name is served by this build's server
#      (a rule on a metric the server does not have would never fire; a histogram's _sum, _count
#      and _bucket by the histogram's own TYPE line).
# promtool comes from Debian's prometheus package, fetched with apt-get download and unpacked into
# a cache folder (not installed: that would start a Prometheus service).
#   scripts/test-alert-rules.sh BUILD_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=$(cd "${1:-build}" && pwd)
RULES=packaging/prometheus/paxsense-alerts.yml
CACHE=${PAXSENSE_PROMTOOL_DIR:-/tmp/paxsense-promtool}
PROMTOOL=$CACHE/root/usr/bin/promtool
if [ ! -x "$PROMTOOL" ]; then
  mkdir -p "$CACHE"
  (cd "$CACHE" && { apt-get download prometheus >/dev/null 2>&1 || { apt-get update -qq && apt-get download prometheus; }; })
  dpkg -x "$CACHE"/prometheus_*.deb "$CACHE/root"
fi
"$PROMTOOL" --version | head -1

"$PROMTOOL" check rules "$RULES"
(cd tests/packaging && "$PROMTOOL" test rules paxsense-alerts.test.yml)

# A server as an operator runs it (TLS, a database cap), for its /metrics.
tmp=$(mktemp -d)
server_pid=
cleanup() {
  [ -n "$server_pid" ] && kill "$server_pid" 2>/dev/null && wait "$server_pid" 2>/dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT
"$BUILD/server/paxsense-server" --listen 127.0.0.1:0 --db "$tmp/db.sqlite" --self-signed "$tmp/tls" --admin-key-file "$tmp/admin.key" \
  --max-db-mb 100 >"$tmp/server.log" 2>&1 &
server_pid=$!
url=
for _ in $(seq 1 100); do
  url=$(grep -o 'listening on https://127.0.0.1:[0-9]*' "$tmp/server.log" | head -1 | sed 's/listening on //') || true
  [ -n "$url" ] && break
  kill -0 "$server_pid" 2>/dev/null || { cat "$tmp/server.log"; echo "test-alert-rules: the server exited"; exit 1; }
  sleep 0.1
done
[ -n "$url" ] || { cat "$tmp/server.log"; echo "test-alert-rules: the server did not start"; exit 1; }
metrics=$(curl -sf --max-time 10 --cacert "$tmp/tls/cert.pem" "$url/metrics")
names=$(grep -v '^\s*#' "$RULES" | grep -oE '\b(paxsense|process)_[a-z0-9_]+' | sort -u)
[ -n "$names" ] || { echo "test-alert-rules: no metric names found in $RULES"; exit 1; }
missing=0
for n in $names; do
  # A histogram's _sum, _count and _bucket series are typed under its own name.
  base=$(sed -E 's/_(sum|count|bucket)$//' <<<"$n")
  if ! grep -q "^# TYPE $n " <<<"$metrics" && ! grep -qE "^# TYPE $base (histogram|summary)$" <<<"$metrics"; then
    echo "test-alert-rules: $RULES names $n, which the server's /metrics does not serve"
    missing=1
  fi
done
[ "$missing" = 0 ] || exit 1
echo "test-alert-rules: $(wc -w <<<"$names") metrics named by the rules, all served"
