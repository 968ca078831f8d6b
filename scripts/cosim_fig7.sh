#!/usr/bin/env bash
# Fig. 7 co-simulation: plant, energy monitor and cruise regulator as separate processes (lockstep),
# from 5 m/s and from 20 m/s, recorded to CSV and rendered to docs/figures/fig7_cruise_regulator.png.
# Usage: scripts/cosim_fig7.sh [BUILD_DIR]   (default: $ECOFLIGHT_BUILD_DIR or build)
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${1:-${ECOFLIGHT_BUILD_DIR:-$ROOT/build}}
B=$BUILD/services
OUT=$(mktemp -d /tmp/ecoflight-fig7.XXXXXX)
# A private topic prefix keeps concurrent runs on the same domain apart.
export ECOFLIGHT_TOPIC_PREFIX="fig7_$$/"
for v0 in 5 20; do
  sed "s/initial_airspeed_mps: .*/initial_airspeed_mps: $v0/" "$ROOT/deploy/config/cosim_fig7.yaml" > "$OUT/from_$v0.yaml"
  C=$OUT/from_$v0.yaml
  "$B/recorder/ecoflight-recorder" -c "$C" -o "$OUT/from_$v0" 2> "$OUT/recorder_$v0.log" &
  "$B/energy_monitor/ecoflight-energy-monitor" -c "$C" 2> "$OUT/monitor_$v0.log" &
  "$B/cruise_regulator/ecoflight-cruise-regulator" -c "$C" 2> "$OUT/regulator_$v0.log" &
  "$B/plant/ecoflight-plant" -c "$C" 2>&1 | grep -E "finished|throughput|error" || true
  wait
  tail -1 "$OUT/from_$v0/energy_state.csv" | awk -F, -v v0="$v0" '{printf "from %s m/s: final airspeed %.4f m/s, model EPM %.4f J/m (Root)\n", v0, $5, $19}'
done
/usr/bin/python3 "$ROOT/scripts/plot_fig7.py" "$ROOT/docs/figures/fig7_cruise_regulator.png" "$OUT/from_5" "$OUT/from_20"
echo "CSV and logs in $OUT"
