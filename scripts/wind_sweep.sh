#!/usr/bin/env bash
# Issue 12: the whole delivery flight in each wind scenario of deploy/config/wind/, flown once with
# the paper's regulator (cruise_regulator.objective: epm) and once with the wind-aware one (epgm),
# every service a process (deploy/local/ecoflight-launch, lockstep). Writes OUT/wind_sweep.csv
# (one row per flight: cruise energy per ground metre from eq. 28, cruise time, the airspeed it
# settled to, the monitor's wind estimate) and OUT/epgm_optimum.csv (the offline optimum of the
# EPM model, ecoflight-epm --wind), then docs/figures/wind_regulation.png.
#
#   scripts/wind_sweep.sh [BUILD_DIR] [OUT_DIR] [SCENARIOS...]
#   scripts/wind_sweep.sh build build/results/wind head6 tail3
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=$(cd "${1:-$ROOT/build}" && pwd)
OUT=${2:-$BUILD/results/wind}
shift $(( $# > 2 ? 2 : $# )) || true
SCENARIOS=("$@")
[ ${#SCENARIOS[@]} -gt 0 ] || SCENARIOS=(head9 head6 head3 calm tail3 tail6 gusts)
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)

"$BUILD/services/ecoflight-epm" --wind --wind-from -10 --wind-to 7 --wind-step 0.25 > "$OUT/epgm_optimum.csv"
echo "scenario,objective,steady_tailwind_mps,outcome,cruise_duration_s,cruise_ground_m,cruise_energy_eq28_J,cruise_eq28_Jpgm,settled_airspeed_mps,wind_estimate_mps,touchdown_error_m,touchdown_vertical_speed_mps,touchdown_within_limits,wall_s" > "$OUT/wind_sweep.csv"
for sc in "${SCENARIOS[@]}"; do
  base="$ROOT/deploy/config/wind/$sc.yaml"
  [ -f "$base" ] || { echo "wind_sweep: no scenario $base" >&2; exit 2; }
  for obj in epm epgm; do
    run="$OUT/$sc-$obj"
    rm -rf "$run" && mkdir -p "$run"
    printf 'base: %s\ncruise_regulator:\n  objective: %s\n' "$base" "$obj" > "$run/config.yaml"
    t0=$(date +%s.%N)
    if ! "$ROOT/deploy/local/ecoflight-launch" -b "$BUILD" -c "$run/config.yaml" -o "$run" --record > "$run/launch.log" 2>&1; then
      echo "wind_sweep: $sc/$obj did not end with exit 0 (aborted, or landed outside the limits; see $run/launch.log)" >&2
    fi
    t1=$(date +%s.%N)
    /usr/bin/python3 - "$run" "$sc" "$obj" "$t0" "$t1" "$base" >> "$OUT/wind_sweep.csv" <<'EOF'
import csv, statistics, sys
run, sc, obj, t0, t1, base = sys.argv[1:7]
wall = round(float(t1) - float(t0), 2)
summary = dict(csv.reader(open(f"{run}/report/summary.csv")))
phases = {r["phase"]: r for r in csv.DictReader(open(f"{run}/report/phases.csv"))}
cruise = phases.get("cruise", {})
t_end = float(cruise.get("end_s", "nan"))
# The settled airspeed and wind estimate: medians over the cruise's last 60 s (the recorder's
# per-step energy states).
air, wind = [], []
for r in csv.DictReader(open(f"{run}/recording/energy_state.csv")):
    t = int(r["sim_time_ns"]) * 1e-9
    if int(r["phase"]) == 2 and t_end - 60.0 <= t <= t_end:
        air.append(float(r["airspeed_mps"])); wind.append(float(r["wind_along_track_mps"]))
steady = 0.0
for line in open(base):
    if line.strip().startswith("steady_x_mps:"):
        steady = float(line.split(":")[1])
ground = float(cruise.get("ground_distance_m", "nan")); energy = float(cruise.get("energy_eq28_J", "nan"))
print(",".join(str(v) for v in [sc, obj, steady, summary.get("outcome", "?"), summary.get("cruise_duration_s", "nan"), ground, energy,
                                energy / ground if ground > 0 else float("nan"),
                                statistics.median(air) if air else float("nan"), statistics.median(wind) if wind else float("nan"),
                                summary.get("touchdown_position_error_m", "nan"), summary.get("touchdown_vertical_speed_mps", "nan"),
                                summary.get("touchdown_within_limits", "0"), wall]))
EOF
    tail -1 "$OUT/wind_sweep.csv"
  done
done
/usr/bin/python3 "$ROOT/scripts/plot_wind.py" "$OUT" "$ROOT/docs/figures/wind_regulation.png"
