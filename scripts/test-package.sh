#!/usr/bin/env bash
# The installed layout and the packages: `cmake --install` of the server into a temporary root
# serves its pages from PREFIX/share/paxsense/web with no --web-root, and the .debs of
# scripts/package.sh hold the programs, the pages and the units, with their library Depends and
# the user-making postinst. Any miss fails.
#   scripts/test-package.sh BUILD_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
B=$(cd "${1:-build}" && pwd)
tmp=$(mktemp -d)
pid=""
cleanup() { [ -n "$pid" ] && kill "$pid" 2>/dev/null; wait 2>/dev/null || true; rm -rf "$tmp"; }
trap cleanup EXIT
fail() { echo "test-package: $*"; [ -f "$tmp/server.log" ] && cat "$tmp/server.log"; exit 1; }

DESTDIR="$tmp/root" cmake --install "$B" --prefix /usr >/dev/null
for f in usr/bin/paxsense-server usr/bin/paxsense-agent usr/bin/paxsense usr/share/paxsense/web/index.html \
         usr/share/paxsense/web/vendor/uPlot.iife.min.js usr/lib/systemd/system/paxsense-server.service usr/lib/systemd/system/paxsense-agent.service; do
  [ -e "$tmp/root/$f" ] || fail "cmake --install left out $f"
done
[ -e "$tmp/root/usr/share/paxsense/web/.bundled" ] && fail "the build's marker file was installed"

# The installed server, no --web-root: its pages from ../share/paxsense/web.
(cd "$tmp" && exec "$tmp/root/usr/bin/paxsense-server" --listen 127.0.0.1:0 --db "$tmp/db/fleet.db" --self-signed "$tmp/tls" \
   --admin-key-file "$tmp/admin.key" > "$tmp/server.log" 2>&1) &
pid=$!
port=""
for _ in $(seq 1 100); do  # the port it was given, from its "listening on" line
  port=$(sed -n 's|.*listening on https://127.0.0.1:\([0-9]*\) .*|\1|p' "$tmp/server.log")
  [ -n "$port" ] && curl -sf --cacert "$tmp/tls/cert.pem" "https://127.0.0.1:$port/healthz" >/dev/null 2>&1 && break
  sleep 0.1
done
[ -n "$port" ] || fail "the installed server did not start"
page=$(curl -sf --cacert "$tmp/tls/cert.pem" "https://127.0.0.1:$port/") || fail "the installed server did not serve /"
grep -q "<title>" <<<"$page" || fail "/ is not the dashboard page"
curl -sf --cacert "$tmp/tls/cert.pem" "https://127.0.0.1:$port/device.js" >/dev/null || fail "the installed server did not serve /device.js"
kill "$pid"; wait "$pid" 2>/dev/null || true; pid=""
echo "test-package: the installed server serves its pages from /usr/share/paxsense/web"

# The packages.
bash scripts/package.sh "$B" >/dev/null
for name in paxsense-server paxsense-agent paxsense-tools; do
  deb=$(ls "$B"/packages/${name}_*.deb 2>/dev/null | head -1)
  [ -n "$deb" ] || fail "no $name package"
  depends=$(dpkg-deb -f "$deb" Depends)
  grep -q "libc6" <<<"$depends" || fail "$name: Depends lacks libc6: '$depends'"
  files=$(dpkg-deb -c "$deb")
  case $name in
    paxsense-server) want="./usr/bin/paxsense-server ./usr/share/paxsense/web/index.html ./usr/lib/systemd/system/paxsense-server.service
                           ./usr/lib/systemd/system/paxsense-server-backup.service ./usr/lib/systemd/system/paxsense-server-backup.timer
                           ./usr/share/paxsense/prometheus/paxsense-alerts.yml"
                     grep -q "libsqlite3" <<<"$depends" || fail "$name: Depends lacks libsqlite3: '$depends'" ;;
    paxsense-agent)  want="./usr/bin/paxsense-agent ./usr/lib/systemd/system/paxsense-agent.service" ;;
    paxsense-tools)  want="./usr/bin/paxsense" ;;
  esac
  for f in $want; do grep -q " $f\$" <<<"$files" || fail "$name lacks $f"; done
  if [ "$name" != paxsense-tools ]; then
    dpkg-deb --ctrl-tarfile "$deb" | tar -t | grep -q "postinst" || fail "$name has no postinst"
  fi
  # Stripped: no debug sections in the program.
  mkdir -p "$tmp/x-$name" && dpkg-deb -x "$deb" "$tmp/x-$name"
  for bin in "$tmp/x-$name"/usr/bin/*; do
    readelf -S "$bin" | grep -q "\.debug_info" && fail "$name: $(basename "$bin") is not stripped"
  done
  echo "test-package: $name ok ($(du -h "$deb" | cut -f1); Depends: $depends)"
done
