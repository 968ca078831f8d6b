#!/usr/bin/env bash
# Growth benchmarks of issue 11, as timed CLI runs (docs/performance.md "Growth"):
#   optimizer: the landing (paper eq. 29) cold, and its warm re-solve from 1 s along the solution,
#              for N = 125, 250, 500, 1000, 2000 collocation nodes (ecoflight-plan; wall time of the
#              solve as the tool reports it, iterations, peak RSS);
#   vehicles:  the lockstep Fig. 7 cruise with V = 1, 2, 4, 8 vehicles on one DDS domain, each its own
#              plant, energy monitor and cruise regulator (ECOFLIGHT_VEHICLE_ID), all at once; every
#              plant's steps/s; once with all vehicles on the same topics, once with a topic prefix
#              per vehicle (GROWTH_VEHICLES="1 2" picks the counts).
# Writes OUT/growth_optimizer.csv and OUT/growth_vehicles.csv, then the plots
# docs/figures/growth_optimizer.png and docs/figures/growth_vehicles.png (scripts/plot_growth.py).
# Usage: scripts/bench_growth.sh [BUILD_DIR] [OUT_DIR] [SIM_SECONDS] [what: all|optimizer|vehicles]
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${1:-${ECOFLIGHT_BUILD_DIR:-$ROOT/build}}
OUT=${2:-$ROOT/docs/results}
SIM_S=${3:-60}
WHAT=${4:-all}
B=$BUILD/services
mkdir -p "$OUT"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

if [ "$WHAT" = all ] || [ "$WHAT" = optimizer ]; then
  echo "nodes,status,iterations,solve_time_s,warm_status,warm_iterations,warm_solve_time_s,peak_rss_MB" > "$OUT/growth_optimizer.csv"
  for n in 125 250 500 1000 2000; do
    /usr/bin/time -f "%M" -o "$tmp/rss" "$B/trajectory_optimizer/ecoflight-plan" landing -q -N $n --resolve-from 1 > "$tmp/plan.txt" 2>&1 || true
    st=$(sed -n 's/^status: //p' "$tmp/plan.txt" | head -1)
    it=$(sed -n 's/^iterations: //p' "$tmp/plan.txt" | head -1)
    t=$(sed -n 's/^solve_time_s: //p' "$tmp/plan.txt" | head -1)
    w=$(grep '^warm re-solve' "$tmp/plan.txt" || true)
    wst=$(echo "$w" | sed -n 's/.*status: \([A-Za-z_]*\).*/\1/p')
    wit=$(echo "$w" | sed -n 's/.*iterations: \([0-9]*\).*/\1/p')
    wt=$(echo "$w" | sed -n 's/.*solve_time_s: \([0-9.]*\).*/\1/p')
    rss=$(awk '{printf "%.1f", $1 / 1024}' "$tmp/rss")
    echo "$n,$st,$it,$t,$wst,$wit,$wt,$rss" | tee -a "$OUT/growth_optimizer.csv"
  done
fi

if [ "$WHAT" = all ] || [ "$WHAT" = vehicles ]; then
  echo "layout,vehicles,vehicle_id,steps,steps_per_s,step_p50_us,step_p99_us" > "$OUT/growth_vehicles.csv"
  C=$tmp/cfg.yaml
  sed -e "s/duration_s: .*/duration_s: $SIM_S/" -e "s/startup_min_plant_readers: .*/startup_min_plant_readers: 1/" \
    "$ROOT/deploy/config/cosim_fig7.yaml" > "$C"
  # shared: every vehicle on the same topics (keyed by vehicle_id; each reader filters after
  # delivery); prefix: each vehicle its own topic prefix (ECOFLIGHT_TOPIC_PREFIX), same domain.
  for layout in shared prefix; do
  for v in ${GROWTH_VEHICLES:-1 2 4 8}; do
    pids=()
    for id in $(seq 1 $v); do
      if [ $layout = shared ]; then export ECOFLIGHT_TOPIC_PREFIX="growth_$$_$v/"; else export ECOFLIGHT_TOPIC_PREFIX="growth_$$_${v}_$id/"; fi
      ECOFLIGHT_VEHICLE_ID=$id "$B/energy_monitor/ecoflight-energy-monitor" -c "$C" 2> /dev/null &
      ECOFLIGHT_VEHICLE_ID=$id "$B/cruise_regulator/ecoflight-cruise-regulator" -c "$C" 2> /dev/null &
      ECOFLIGHT_VEHICLE_ID=$id "$B/plant/ecoflight-plant" -c "$C" 2> "$tmp/plant_${v}_${id}.log" &
      pids+=($!)
    done
    for p in "${pids[@]}"; do wait "$p" || echo "a plant of the $v-vehicle run failed" >&2; done
    wait
    for id in $(seq 1 $v); do
      line=$(grep 'throughput:' "$tmp/plant_${v}_${id}.log" | sed 's/.*throughput: //')
      # "53829 steps in 24.754 s wall = 2175 steps/s; step latency p50 159.3 us, p99 2171.7 us, ..."
      steps=$(echo "$line" | sed -n 's/^\([0-9]*\) steps.*/\1/p')
      sps=$(echo "$line" | sed -n 's/.*= \([0-9.]*\) steps\/s.*/\1/p')
      p50=$(echo "$line" | sed -n 's/.*p50 \([0-9.]*\) us.*/\1/p')
      p99=$(echo "$line" | sed -n 's/.*p99 \([0-9.]*\) us.*/\1/p')
      echo "$layout,$v,$id,$steps,$sps,$p50,$p99" | tee -a "$OUT/growth_vehicles.csv"
    done
  done
  done
fi
dpkg-query -W -f='${Status}' python3-matplotlib 2>/dev/null | grep -q "install ok installed" &&
  /usr/bin/python3 "$ROOT/scripts/plot_growth.py" "$OUT" "${GROWTH_FIGURES:-$ROOT/docs/figures}" || echo "python3-matplotlib missing: no plots" >&2
