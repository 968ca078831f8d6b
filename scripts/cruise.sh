#!/usr/bin/env bash
# One lockstep cruise co-simulation (paper Fig. 7): recorder, energy monitor and cruise regulator
# start in the background, the plant runs in the foreground; prints a summary.
#   usage: scripts/cruise.sh START_AIRSPEED_MPS OUT_DIR [BUILD_DIR]
# The config is deploy/config/cosim_fig7.yaml with plant.initial_airspeed_mps replaced.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
v0=$1
out=$2
B=${3:-${ECOFLIGHT_BUILD_DIR:-$ROOT/build}}/services
mkdir -p "$out"
cfg=$out/config.yaml
sed "s/initial_airspeed_mps: .*/initial_airspeed_mps: $v0/" "$ROOT/deploy/config/cosim_fig7.yaml" > "$cfg"
# A private topic prefix keeps concurrent runs on one domain apart.
export ECOFLIGHT_TOPIC_PREFIX=${ECOFLIGHT_TOPIC_PREFIX:-cruise_$$_${v0}/}

pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT
"$B/recorder/ecoflight-recorder" -c "$cfg" -o "$out" 2> "$out/recorder.log" & pids+=($!)
"$B/energy_monitor/ecoflight-energy-monitor" -c "$cfg" 2> "$out/energy_monitor.log" & pids+=($!)
"$B/cruise_regulator/ecoflight-cruise-regulator" -c "$cfg" 2> "$out/cruise_regulator.log" & pids+=($!)
rc=0
"$B/plant/ecoflight-plant" -c "$cfg" 2> "$out/plant.log" || rc=$?
for p in "${pids[@]}"; do wait "$p" || rc=$((rc ? rc : $?)); done
pids=()
if [ $rc -ne 0 ]; then
  echo "cruise from $v0 m/s failed (exit $rc); logs in $out:" >&2
  grep -h -E "error|timeout" "$out"/*.log >&2 || true
  exit $rc
fi

# Settling: the last time after the trigger at which the airspeed was outside +-0.1 m/s of the
# model's own optimum (ecoflight-epm computes it from the same config).
opt=$("$B/ecoflight-epm" --config "$cfg" --from 1 --to 1 2>&1 >/dev/null | awk '$2 == "root" { sub("airspeed_mps=", "", $3); print $3 }')
trigger=$(awk '/trigger_time_s:/ { print $2 }' "$cfg")
awk -F, -v v0="$v0" -v opt="$opt" -v trig="${trigger:-4}" -v thr="$(grep -h throughput "$out/plant.log" | sed 's/.*throughput: //')" '
  NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
  { t = $col["sim_time_ns"] / 1e9; v = $col["airspeed_mps"]; e = $col["epm_model_Jpm"]; E = $col["energy_eq28_J"]
    if (t >= trig && (v - opt > 0.1 || opt - v > 0.1)) last = t }
  END { printf "cruise from %s m/s: airspeed %.4f m/s, model EPM %.4f J/m (Root), optimum %.4f m/s, settling %.2f s after the %.0f s trigger, eq.28 energy %.1f J over %.1f s\n", v0, v, e, opt, last - trig, trig, E, t
        printf "  %s\n", thr }' "$out/energy_state.csv"
