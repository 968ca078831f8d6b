#!/bin/bash
# The faulted cruise of ctest net_loss10_lockstep (the Fig. 7 cruise from 5 m/s, regulator on at 1 s,
# 600 steps, the recorder waited for; 10 % of every service's received user datagrams lost, seed 7),
# by hand, with extra config lines, to measure what the loss-repair keys buy (docs/reliability.md,
# "Network faults"). Prints the plant's throughput, where its waits went, and the md5 of the
# recorder's per-step files (equal to a fault-free run's: DROP=0).
# usage: tests/bench/net_loss_cruise.sh BUILD_DIR NAME DOMAIN ["sim lines"] ["dds lines"]
#   e.g. tests/bench/net_loss_cruise.sh build r5 202 "  lockstep_resend_s: 0.005" "  reliable_heartbeat_period_s: 0.01"
set -u
B=$(cd "$1" && pwd); N=$2; DOM=$3; SIMX=${4:-}; DDSX=${5:-}
D=${TMPDIR:-/tmp}/net_loss_cruise/$N; rm -rf "$D"; mkdir -p "$D"
{ echo "version: 1"; echo "sim:"; echo '  lockstep_wait_for: "energy_monitor,cruise_regulator,recorder"'; echo "  time_mode: lockstep"
  echo "  duration_s: 6"; echo "  startup_min_plant_readers: 2"; [ -n "$SIMX" ] && echo "$SIMX"
  echo "plant:"; echo "  initial_mode: cruise"; echo "  initial_airspeed_mps: 5.0"; echo "  clamp_motor_speed: false"
  echo "cruise_regulator:"; echo "  trigger_time_s: 1"; [ -n "$DDSX" ] && { echo "dds:"; echo "$DDSX"; }; } > "$D/config.yaml"
export ECOFLIGHT_DOMAIN_ID=$DOM ECOFLIGHT_TOPIC_PREFIX=netloss_$N/ ECOFLIGHT_NET_DROP_PERCENT=${DROP:-10} ECOFLIGHT_NET_SEED=7
[ "${DROP:-10}" = 0 ] && unset ECOFLIGHT_NET_DROP_PERCENT
pids=()
"$B/services/recorder/ecoflight-recorder" --config "$D/config.yaml" --output-dir "$D/rec" > "$D/recorder.log" 2>&1 & pids+=($!)
"$B/services/energy_monitor/ecoflight-energy-monitor" --config "$D/config.yaml" > "$D/energy_monitor.log" 2>&1 & pids+=($!)
"$B/services/cruise_regulator/ecoflight-cruise-regulator" --config "$D/config.yaml" > "$D/cruise_regulator.log" 2>&1 & pids+=($!)
"$B/services/plant/ecoflight-plant" --config "$D/config.yaml" > "$D/plant.log" 2>&1 & pids+=($!)
rc=0; for p in "${pids[@]}"; do wait "$p" || rc=$?; done
echo "$N: exit $rc"; grep -h 'throughput\|lockstep waits' "$D/plant.log" | sed 's/.*\[plant\] //'
(cd "$D/rec" && md5sum plant_state.csv energy_state.csv airspeed_command.csv)
exit $rc
