#!/usr/bin/env bash
# Lockstep throughput of the three co-simulation processes (plant, energy monitor, cruise regulator;
# no recorder): the plant logs steps/s and the p50/p99 latency of one step at the end.
# Usage: scripts/bench_cosim.sh [BUILD_DIR] [SIM_SECONDS] [SIM_KEY=VALUE ...]
#   (default build dir: $ECOFLIGHT_BUILD_DIR or build; 100 s). Each SIM_KEY=VALUE sets a `sim.` key
#   of the Fig. 7 config, e.g. lockstep_spin_us=50 or plant_state_reliable=true (the levers of
#   docs/performance.md). ECOFLIGHT_BENCH_RECORDER=1 adds the recorder as a fourth lockstep participant
#   (sim.lockstep_wait_for gains "recorder": step k+1 only after it wrote step k), writing to a
#   temporary directory. ECOFLIGHT_BENCH_WRAP runs the plant under a command, e.g. a profiler:
#   ECOFLIGHT_BENCH_WRAP="perf record -a -g -o /tmp/cosim.perf --" (docs/performance.md).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${1:-${ECOFLIGHT_BUILD_DIR:-$ROOT/build}}
SECONDS_SIM=${2:-100}
B=$BUILD/services
C=$(mktemp /tmp/ecoflight-bench.XXXXXX.yaml)
sed -e "s/duration_s: .*/duration_s: $SECONDS_SIM/" -e "s/startup_min_plant_readers: .*/startup_min_plant_readers: 1/" \
  "$ROOT/deploy/config/cosim_fig7.yaml" > "$C"
for kv in "${@:3}"; do
  key=${kv%%=*} value=${kv#*=}
  if grep -q "^  $key:" "$C"; then sed -i "s/^  $key: .*/  $key: $value/" "$C"; else sed -i "s/^sim:$/sim:\n  $key: $value/" "$C"; fi
done
export ECOFLIGHT_TOPIC_PREFIX="bench_$$/"
REC=""
if [ "${ECOFLIGHT_BENCH_RECORDER:-0}" = 1 ]; then
  REC=$(mktemp -d /tmp/ecoflight-bench-rec.XXXXXX)
  sed -i "s/^sim:$/sim:\n  lockstep_wait_for: \"energy_monitor,cruise_regulator,recorder\"/; s/startup_min_plant_readers: .*/startup_min_plant_readers: 2/" "$C"
  "$B/recorder/ecoflight-recorder" -c "$C" -o "$REC" 2> /dev/null &
fi
"$B/energy_monitor/ecoflight-energy-monitor" -c "$C" 2> /dev/null &
"$B/cruise_regulator/ecoflight-cruise-regulator" -c "$C" 2> /dev/null &
read -r -a WRAP <<< "${ECOFLIGHT_BENCH_WRAP:-}"
"${WRAP[@]}" "$B/plant/ecoflight-plant" -c "$C" 2>&1 | grep -E "throughput|per step|error"
wait
rm -f "$C"
if [ -n "$REC" ]; then rm -rf "$REC"; fi
