#!/usr/bin/env bash
# The agent's budget at 100 Hz: CPU and instructions per second of input, peak RSS, and bytes
# uploaded, for a 10-minute simulated log replayed as fast as possible into a real server.
#   bash bench/agent_budget.sh [BUILD_DIR]
# Instructions come from valgrind --tool=callgrind (repeatable whatever else runs); CPU and
# peak RSS from /usr/bin/time. The replay parses CSV text, which a live sensor does not, so
# the figures are an upper bound for the sensor path.
set -euo pipefail
cd "$(dirname "$0")/.."
B=$(cd "${1:-build}" && pwd)
W=$(mktemp -d)
trap 'kill $spid 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$W"' EXIT
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
"$B/server/paxsense-server" --listen 127.0.0.1:$port --db "$W/db" --self-signed "$W/tls" --admin-key-file "$W/admin.key" \
  --rate-limit-per-token 0 2>"$W/server.log" &
spid=$!
for _ in $(seq 100); do curl -fsS --cacert "$W/tls/cert.pem" https://127.0.0.1:$port/healthz >/dev/null 2>&1 && break; sleep 0.1; done
KEY=$(cat "$W/admin.key")
api() { curl -fsS --cacert "$W/tls/cert.pem" -H "Authorization: Bearer $KEY" "$@"; }
"$B/tools/paxsense" simulate --length-m 9000 --speed-kmh 60 --passengers 80 --out "$W/ride.csv" >/dev/null
secs=$(tail -1 "$W/ride.csv" | cut -d, -f1)
run() {  # $1: name, rest: command prefix
  local name=$1; shift
  api -o /dev/null -X POST -H 'Content-Type: application/json' -d "{\"car_id\":\"$name\",\"label\":\"$name\",\"car_class\":\"metro-zhou2009\"}" https://127.0.0.1:$port/api/v1/cars
  local resp; resp=$(api -X POST https://127.0.0.1:$port/api/v1/cars/$name/devices)
  local tok dev
  tok=$(printf '%s' "$resp" | sed -n 's/.*"token":"\([^"]*\)".*/\1/p'); dev=$(printf '%s' "$resp" | sed -n 's/.*"device_id":"\([^"]*\)".*/\1/p')
  cat > "$W/$name.json" <<JSON
{"server_url":"https://127.0.0.1:$port","token":"$tok","ca_file":"$W/tls/cert.pem","car_id":"$name","device_id":"$dev",
 "spool_dir":"$W/spool-$name","source":{"type":"replay","file":"$W/ride.csv","realtime":false}}
JSON
  "$@" "$B/agent/paxsense-agent" --config "$W/$name.json" --exit-when-drained 2>"$W/$name.log"
}
run timed /usr/bin/time -v -o "$W/time.txt"
run cg valgrind --tool=callgrind --callgrind-out-file="$W/cg.out" -q
cpu=$(awk -F': ' '/User time/ {u=$2} /System time/ {s=$2} END {print u+s}' "$W/time.txt")
rss=$(awk -F': ' '/Maximum resident/ {print $2}' "$W/time.txt")
instr=$(sed -n 's/^summary: //p' "$W/cg.out")
bytes=$(grep -o ', [0-9]* bytes' "$W/timed.log" | awk '{s+=$2} END {print s}')
made=$(grep -c ' summary seq ' "$W/timed.log")
python3 - "$secs" "$cpu" "$rss" "$instr" "$bytes" "$made" <<'PY'
import sys
secs, cpu, rss, instr, nbytes, made = float(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5]), int(sys.argv[6])
print(f"agent budget: {secs:.0f} s of 100 Hz input (one 9 km ride), {made} summaries, {nbytes:.0f} B of summaries")
print(f"  CPU {cpu:.2f} s in all: {cpu/secs*100:.3f} % of one core of this machine per second of input")
print(f"  instructions {instr:.3e}: {instr/secs:.3e} per second of input (whole process: start-up, TLS, CSV parsing, upload)")
print(f"  peak RSS {rss/1024:.1f} MiB")
a53 = 1.2e9 * 0.8
print(f"  at {a53:.2e} instructions/s (Raspberry Pi 3, Cortex-A53 1.2 GHz, IPC 0.8 assumed): {instr/secs/a53*100:.3f} % of one core")
per = nbytes / made
# A service day: 18 h, half of it moving (an interim summary every 20 s while moving), 500 rides.
day = (9 * 3600 / 20 + 500) * per
print(f"  uploads: {per:.0f} B per summary; a service day (18 h, half moving, 500 rides) ≈ {day/1e6:.2f} MB of summaries (before HTTP/TLS overhead)")
PY
