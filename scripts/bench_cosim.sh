#!/usr/bin/env bash
# Lockstep throughput of the three co-simulation processes (plant, energy monitor, cruise regulator;
# no recorder): the plant logs steps/s and the p50/p99 latency of one step at the end.
# Usage: scripts/bench_cosim.sh [BUILD_DIR] [SIM_SECONDS]   (default build dir: $ECOFLIGHT_BUILD_DIR or build; 100 s)
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${1:-${ECOFLIGHT_BUILD_DIR:-$ROOT/build}}
SECONDS_SIM=${2:-100}
B=$BUILD/services
C=$(mktemp /tmp/ecoflight-bench.XXXXXX.yaml)
sed -e "s/duration_s: .*/duration_s: $SECONDS_SIM/" -e "s/startup_min_plant_readers: .*/startup_min_plant_readers: 1/" \
  "$ROOT/deploy/config/cosim_fig7.yaml" > "$C"
export ECOFLIGHT_TOPIC_PREFIX="bench_$$/"
"$B/energy_monitor/ecoflight-energy-monitor" -c "$C" 2> /dev/null &
"$B/cruise_regulator/ecoflight-cruise-regulator" -c "$C" 2> /dev/null &
"$B/plant/ecoflight-plant" -c "$C" 2>&1 | grep -E "throughput|error"
wait
rm -f "$C"
