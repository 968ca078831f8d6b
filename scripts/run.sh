#!/usr/bin/env bash
# The main job: build, then co-simulate the cruise phase (paper Fig. 7) as separate DDS processes in
# lockstep, from 5 m/s and from 20 m/s; the regulator switches on at 4 s and drives the airspeed to
# the EPM optimum. Recordings (CSV) and logs go to build/results/cruise_from_*/.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${ECOFLIGHT_BUILD_DIR:-$ROOT/build}
"$ROOT/scripts/setup.sh"
for v0 in 5 20; do
  "$ROOT/scripts/cruise.sh" "$v0" "$BUILD/results/cruise_from_$v0" "$BUILD"
done
echo "recordings: $BUILD/results/cruise_from_{5,20}/ (plant_state.csv, energy_state.csv, airspeed_command.csv)"
