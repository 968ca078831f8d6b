#!/usr/bin/env bash
# The main job: build, then fly the whole delivery mission (take-off, cruise, landing) as separate
# DDS processes in lockstep (deploy/local/ecoflight-launch), print the phase table and render the
# report's figures. Report, plans and logs go to build/results/mission/.
#   --fig7     the paper's Fig. 7 cruise scenario instead (from 5 and 20 m/s; build/results/cruise_from_*/)
#   --record   also record every topic at every step (build/results/mission/recording/; slower)
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${ECOFLIGHT_BUILD_DIR:-$ROOT/build}
FIG7=0
LAUNCH_ARGS=()
for a in "$@"; do
  case "$a" in
    --fig7) FIG7=1 ;;
    --record) LAUNCH_ARGS+=(--record) ;;
    -h|--help) sed -n '2,7p' "$0"; exit 0 ;;
    *) echo "run.sh: unknown argument '$a' (--fig7, --record)" >&2; exit 2 ;;
  esac
done
"$ROOT/scripts/setup.sh"
if [ $FIG7 -eq 1 ]; then
  for v0 in 5 20; do
    "$ROOT/scripts/cruise.sh" "$v0" "$BUILD/results/cruise_from_$v0" "$BUILD"
  done
  echo "recordings: $BUILD/results/cruise_from_{5,20}/ (plant_state.csv, energy_state.csv, airspeed_command.csv)"
  exit 0
fi
OUT=$BUILD/results/mission
rm -rf "$OUT"
start=$(date +%s%N)
rc=0
"$ROOT/deploy/local/ecoflight-launch" -b "$BUILD" -o "$OUT" "${LAUNCH_ARGS[@]}" || rc=$?
wall=$(awk -v a="$start" -v b="$(date +%s%N)" 'BEGIN { printf "%.1f", (b - a) / 1e9 }')
if [ $rc -ne 0 ]; then
  echo "mission failed (ecoflight-launch exit code $rc); logs in $OUT/logs" >&2
  [ -f "$OUT/report/report.md" ] && echo "report: $OUT/report/report.md" >&2
  exit $rc
fi
/usr/bin/python3 "$ROOT/scripts/plot_mission.py" "$OUT/report" >&2
grep -h "throughput" "$OUT/logs/plant.log" | sed 's/.*throughput: /plant: /'
echo "whole mission in $wall s wall (launch, plans and lockstep); report: $OUT/report/report.md"
