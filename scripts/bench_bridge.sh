#!/usr/bin/env bash
# The Foxglove bridge's rate and latency under a lockstep cruise (docs/performance.md, "Foxglove
# bridge"): plant, energy monitor and cruise regulator as fast as lockstep goes, the bridge with
# --max-rate MAX_RATE (0: every sample), and the official @foxglove/ws-protocol client
# (tests/web/foxglove_client.mjs) on plant/state for COUNT samples. Prints the plant's throughput,
# the client's rate and bridge-to-client latency, and the bridge's own count (received, forwarded,
# DDS latency, frames dropped for a full client queue).
#   scripts/bench_bridge.sh [BUILD_DIR] [SIM_SECONDS (300)] [MAX_RATE (0)] [COUNT (10000)]
# Needs scripts/setup-web.sh (node and tests/web/node_modules).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${1:-${ECOFLIGHT_BUILD_DIR:-$ROOT/build}}
SIM_S=${2:-300}
RATE=${3:-0}
COUNT=${4:-10000}
PORT=${ECOFLIGHT_BENCH_PORT:-18765}
B=$BUILD/services
W=$(mktemp -d /tmp/ecoflight-bench-bridge.XXXXXX)
sed -e "s/duration_s: .*/duration_s: $SIM_S/" -e "s/startup_min_plant_readers: .*/startup_min_plant_readers: 1/" \
  "$ROOT/deploy/config/cosim_fig7.yaml" > "$W/config.yaml"
export ECOFLIGHT_TOPIC_PREFIX="bench_bridge_$$/"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT
"$B/foxglove_bridge/ecoflight-foxglove-bridge" -c "$W/config.yaml" --port "$PORT" --max-rate "$RATE" 2> "$W/bridge.log" &
bridge=$!
pids+=($bridge)
"$B/energy_monitor/ecoflight-energy-monitor" -c "$W/config.yaml" 2> "$W/monitor.log" & pids+=($!)
"$B/cruise_regulator/ecoflight-cruise-regulator" -c "$W/config.yaml" 2> "$W/regulator.log" & pids+=($!)
"$B/tools/ecoflight-status" -c "$W/config.yaml" --wait foxglove_bridge,energy_monitor,cruise_regulator --timeout 30 -q
node "$ROOT/tests/web/foxglove_client.mjs" --url "ws://127.0.0.1:$PORT" --topic ecoflight/plant/state --count "$COUNT" \
  --timeout 120 --json-out "$W/client.json" > /dev/null 2> "$W/client.err" &
client=$!
# The plant starts once the client has subscribed (the bridge logs the channel when it advertises
# it; the client subscribes at once): wait for the client's WebSocket session in the bridge's log.
for _ in $(seq 300); do grep -q "client .* connected" "$W/bridge.log" && break; sleep 0.1; done
"$B/plant/ecoflight-plant" -c "$W/config.yaml" 2>&1 | grep -E "throughput|error" | sed 's/.*throughput: /plant: /'
rc=0
wait $client || rc=$?
if [ $rc -eq 0 ]; then
  python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print('client: %d samples at %.0f /s, bridge-to-client latency p50 %.3f ms, p95 %.3f ms, max %.3f ms' % (j['messages'], j['rate_hz'], j['latency_ms']['p50'], j['latency_ms']['p95'], j['latency_ms']['max']))" "$W/client.json"
else
  echo "client: exit $rc: $(tail -2 "$W/client.err")"
fi
kill -TERM $bridge
wait $bridge || true
grep -E "plant/state: |clients: " "$W/bridge.log" | sed 's/.*\[foxglove_bridge\] /bridge: /'
rm -rf "$W"
