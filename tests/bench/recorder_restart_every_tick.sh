#!/usr/bin/env bash
# The cost of sim.recorder_wait_period_steps (docs/performance.md): the four co-simulation services
# in lockstep with the recorder waited for every 5 steps (plant_state_reliable), 60,000 steps; the
# recorder is killed with SIGKILL 3 s into the run and started again 0.5 s later. Prints gaps.csv,
# the rows, duplicates and the plant's throughput.
# Usage: tests/bench/recorder_restart_every_tick.sh [BUILD_DIR] [PERIOD]   (default: build, 5)
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
B=$(cd "${1:-$ROOT/build}" && pwd)/services
PERIOD=${2:-5}
W=$(mktemp -d /tmp/ecoflight-recrestart.XXXXXX)
sed -e "s/duration_s: .*/duration_s: 600/" -e "s/startup_min_plant_readers: .*/startup_min_plant_readers: 2/" \
  -e "s/^sim:$/sim:\n  lockstep_wait_for: \"energy_monitor,cruise_regulator,recorder\"\n  plant_state_reliable: true\n  recorder_wait_period_steps: $PERIOD/" \
  "$ROOT/deploy/config/cosim_fig7.yaml" > "$W/c.yaml"
export ECOFLIGHT_DOMAIN_ID=${ECOFLIGHT_DOMAIN_ID:-77} ECOFLIGHT_TOPIC_PREFIX="recrestart_$$/"
export FASTRTPS_DEFAULT_PROFILES_FILE="$ROOT/deploy/containers/fastdds-udp.xml"  # no shared-memory port of the killed recorder
"$B/recorder/ecoflight-recorder" -c "$W/c.yaml" -o "$W/rec" 2> "$W/recorder1.log" &
R1=$!
"$B/energy_monitor/ecoflight-energy-monitor" -c "$W/c.yaml" 2> "$W/monitor.log" &
M=$!
"$B/cruise_regulator/ecoflight-cruise-regulator" -c "$W/c.yaml" 2> "$W/regulator.log" &
G=$!
sleep 1.5  # the followers start (the plant also waits for its two readers)
"$B/plant/ecoflight-plant" -c "$W/c.yaml" 2> "$W/plant.log" &
P=$!
sleep 3
kill -9 "$R1"
wait "$R1" 2> /dev/null || true
sleep 0.5
"$B/recorder/ecoflight-recorder" -c "$W/c.yaml" -o "$W/rec" 2> "$W/recorder2.log" &
R2=$!
rc=0
for p in "$P" "$M" "$G" "$R2"; do wait "$p" || rc=$?; done
echo "exit codes: $rc (0: all services ended well); logs in $W"
cat "$W/rec/gaps.csv"
/usr/bin/python3 - "$W/rec/plant_state.csv" <<'PY'
import csv, sys
s = [int(r["step"]) for r in csv.DictReader(open(sys.argv[1]))]
print(f"plant_state.csv: {len(s)} rows, steps {s[0]}..{s[-1]}, {len(s) - len(set(s))} duplicates")
PY
grep -h "throughput" "$W/plant.log" | sed 's/.*throughput: /plant: /'
exit $rc
