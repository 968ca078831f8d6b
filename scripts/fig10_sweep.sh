#!/usr/bin/env bash
# Fig. 10 re-run with multi-start (issue 13): the landing at every tf, with and without the
# incentive, from every start (ecoflight-plan --multi-start), keeping the best. Writes
#   OUT/landing_fig10_tf<tf>_incentive_<on|off>.csv  (best solution; only when one converged)
#   OUT/landing_fig10_tf<tf>_incentive_<on|off>.txt  (every start's status, energy, arrival)
#   OUT/fig10_multistart.csv                          (one row per start)
# Usage: scripts/fig10_sweep.sh BUILD OUT [tf ...]   (default tf: 17 18 20 22 25 30)
# Env: ECOFLIGHT_FIG10_TIMEOUT_S (per case, default 900), ECOFLIGHT_FIG10_INCENTIVES (default "on off").
set -euo pipefail
build=${1:?usage: fig10_sweep.sh BUILD OUT [tf ...]}
out=${2:?usage: fig10_sweep.sh BUILD OUT [tf ...]}
shift 2
tfs=("$@")
[ ${#tfs[@]} -eq 0 ] && tfs=(17 18 20 22 25 30)
plan="$build/services/trajectory_optimizer/ecoflight-plan"
timeout_s=${ECOFLIGHT_FIG10_TIMEOUT_S:-900}
mkdir -p "$out"
table="$out/fig10_multistart.csv"
echo "tf_s,incentive,start,status,energy_J,arrival_s,iterations,solve_time_s,candidate,best" > "$table"
for inc in ${ECOFLIGHT_FIG10_INCENTIVES:-on off}; do
  for tf in "${tfs[@]}"; do
    base="$out/landing_fig10_tf${tf}_incentive_${inc}"
    rc=0
    timeout "$timeout_s" "$plan" landing --tf "$tf" --incentive "$inc" --multi-start -q -o "$base.csv" > "$base.txt" 2>&1 || rc=$?
    [ "$rc" -eq 0 ] || rm -f "$base.csv"   # keep converged landings only (a failed solve writes its last iterate)
    [ "$rc" -eq 124 ] && echo "timed out after $timeout_s s" >> "$base.txt"
    # The start table: name, status, energy, arrival, iterations, time [, (bounded problem)] [, <- best]
    awk -v tf="$tf" -v inc="$inc" '
      /^start +status/ { on = 1; next }
      /^multi-start:/ { on = 0 }
      on && NF >= 6 {
        cand = ($0 ~ /bounded problem/) ? 0 : 1; best = ($0 ~ /<- best/) ? 1 : 0
        printf "%s,%s,%s,%s,%s,%s,%s,%s,%d,%d\n", tf, inc, $1, $2, $3, $4, $5, $6, cand, best
      }' "$base.txt" >> "$table"
    printf 'tf %-4s incentive %-3s rc %d: %s\n' "$tf" "$inc" "$rc" "$(grep -E '^multi-start:' "$base.txt" || tail -1 "$base.txt")"
  done
done
echo "wrote $table"
