#!/usr/bin/env bash
# The main job: installs, builds, and runs paxsense-server on https://127.0.0.1:8443 (SQLite under
# ./var, a self-signed certificate made on first run) with a simulated fleet of 2 trains x 4 cars,
# each car its own paxsense-agent with its own device token, uploading real PSD summaries.
# Ctrl-C stops the agents and then the server. Re-running reuses ./var (cars, tokens, spools).
#   PAXSENSE_LISTEN (127.0.0.1:8443), PAXSENSE_TIME_SCALE (1 = real time)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
ROOT=$(pwd)
VAR=$ROOT/var
LISTEN=${PAXSENSE_LISTEN:-127.0.0.1:8443}
URL=https://$LISTEN
SCALE=${PAXSENSE_TIME_SCALE:-1}
mkdir -p "$VAR/agents"

pids=()
server_pid=""
cleanup() {
  # A second signal during the stop (a Ctrl-C pressed twice, or `timeout`, which signals both the
  # script and its process group) must not cut the stop short: ignored until the end.
  trap '' INT TERM
  trap - EXIT
  echo
  echo "demo: stopping ${#pids[@]} agents and the server"
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  if [ -n "$server_pid" ]; then kill -TERM "$server_pid" 2>/dev/null || true; wait "$server_pid" 2>/dev/null || true; fi
  echo "demo: stopped (data kept in $VAR)"
}
trap cleanup INT TERM EXIT

build/server/paxsense-server --listen "$LISTEN" --db "$VAR/paxsense.db" --self-signed "$VAR/tls" \
  --admin-key-file "$VAR/admin.key" --web-root "$ROOT/build/web" --public-read 2>>"$VAR/server.log" &
server_pid=$!
CA=$VAR/tls/cert.pem
for _ in $(seq 1 100); do
  if [ -f "$CA" ] && curl -fsS --cacert "$CA" "$URL/healthz" >/dev/null 2>&1; then break; fi
  if ! kill -0 "$server_pid" 2>/dev/null; then echo "demo: server failed to start:"; tail -5 "$VAR/server.log"; exit 1; fi
  sleep 0.1
done
ADMIN=$(cat "$VAR/admin.key")
api() { curl -sS --cacert "$CA" -H "Authorization: Bearer $ADMIN" "$@"; }

# Provision: 2 trains x 4 cars; a device token per car, kept in var/agents/<car>/ (mode 0600).
seed=1
for train in 1 2; do
  cars=()
  for pos in 1 2 3 4; do
    car="car-${train}0${pos}"
    cars+=("\"$car\"")
    api -o /dev/null -X POST -H 'Content-Type: application/json' \
      -d "{\"car_id\":\"$car\",\"label\":\"${train}0${pos}\",\"car_class\":\"metro-zhou2009\"}" "$URL/api/v1/cars"
    dir=$VAR/agents/$car
    mkdir -p "$dir"
    if [ ! -s "$dir/token" ]; then
      resp=$(api -X POST "$URL/api/v1/cars/$car/devices")
      token=$(printf '%s' "$resp" | sed -n 's/.*"token":"\([^"]*\)".*/\1/p')
      device=$(printf '%s' "$resp" | sed -n 's/.*"device_id":"\([^"]*\)".*/\1/p')
      [ -n "$token" ] || { echo "demo: cannot issue a device for $car: $resp"; exit 1; }
      (umask 077; printf '%s\n' "$token" > "$dir/token"; printf '%s\n' "$device" > "$dir/device_id")
      rm -rf "$dir/spool"
    fi
    cat > "$dir/agent.json" <<JSON
{"server_url": "$URL", "token_file": "$dir/token", "ca_file": "$CA", "car_id": "$car",
 "device_id": "$(cat "$dir/device_id")", "spool_dir": "$dir/spool", "interim_s": 20,
 "source": {"type": "simulator", "seed": $seed, "realtime": true, "time_scale": $SCALE}}
JSON
    seed=$((seed + 1))
  done
  api -o /dev/null -X PUT -H 'Content-Type: application/json' -d "{\"cars\":[$(IFS=,; echo "${cars[*]}")]}" "$URL/api/v1/trains/train-$train"
done

api -o /dev/null -X PUT -H 'Content-Type: application/json' -d '{"name":"Demo line","trains":["train-1","train-2"]}' "$URL/api/v1/lines/line-1"

for dir in "$VAR"/agents/car-*; do
  build/agent/paxsense-agent --config "$dir/agent.json" 2>>"$dir/agent.log" &
  pids+=($!)
done

cat <<MSG

paxsense is running: server + ${#pids[@]} simulated car agents (2 trains x 4 cars).
  Fleet page:        $URL/            (self-signed certificate: $CA)
  Signage:           $URL/signage?train=train-1   (line: $URL/signage?line=line-1&next=1)
  Car page:          $URL/car?id=car-101
  Live feed:         wss://$LISTEN/api/v1/feed?train=train-1   (docs/feed.md)
  GTFS-realtime:     $URL/gtfs-rt/vehicle-positions.pb   (?format=json to read it)
  REST API:          $URL/api/v1/cars   $URL/api/v1/trains/train-1
  Health, metrics:   $URL/healthz       $URL/metrics
  Admin key:         $VAR/admin.key
  Logs:              $VAR/server.log, $VAR/agents/<car>/agent.log
  Try:  curl --cacert $CA $URL/api/v1/trains/train-1
The first summaries arrive about 20 s after each car starts moving. Press Ctrl-C to stop.
MSG
wait "$server_pid"
