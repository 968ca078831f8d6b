#!/usr/bin/env bash
# Fig. 9 fidelity (issue 13), into OUT (docs/results by default):
#   landing_bounds.csv                 the minimum-time landing bound for both masses, both drag
#                                      readings, both tilt bounds, with and without the incentive
#   landing_tf22.csv / _multistart.txt the Fig. 9 landing, best of every start (--multi-start)
#   landing_tf22_free_fall_forced.csv  the paper's free fall forced (motors <= 5 rad/s on 0.3-2.0 s)
#   landing_light_tf22.txt             the 1.631 kg landing at tf = 22 s, every start
# Usage: scripts/fig9_fidelity.sh [BUILD] [OUT]
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-$ROOT/build}
out=${2:-$ROOT/docs/results}
plan="$build/services/trajectory_optimizer/ecoflight-plan"
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

bounds="$out/landing_bounds.csv"
echo "mass_kg,drag,tilt,incentive,arrival_bound_s,rest_bound_s,vertical_rest_s,vertical_arrival_s,horizontal_arrival_s,coupled_arrival_s,coupled_rest_s,thrust_margin_mps2,drag_per_m" > "$bounds"
# bound: arrival >= A s, at rest (so tf) >= R s (vertical: at rest VR s, within 0.5 m VA s, ...;
#   horizontal: within 0.5 m HA s, ...; coupled: within 0.5 m CA s, at rest CR s; thrust margin M m/s^2, k_d K 1/m, ...)
pattern='^bound: arrival >= ([0-9.]+) s, at rest \(so tf\) >= ([0-9.]+) s \(vertical: at rest ([0-9.]+) s, within 0.5 m ([0-9.]+) s.*horizontal: within 0.5 m ([0-9.]+) s.*coupled: within 0.5 m ([0-9.]+) s, at rest ([0-9.]+) s; thrust margin ([0-9.]+) m/s\^2, k_d ([0-9.]+) 1/m.*$'
for mass in 2.57 1.631; do
  for drag in body all_sections; do
    printf 'version: 1\noptimizer:\n  drag: %s\n' "$drag" > "$tmp/$drag.yaml"
    for tilt in euler_box total_tilt; do
      for inc in on off; do
        line=$("$plan" landing --mass "$mass" --config "$tmp/$drag.yaml" --tilt "$tilt" --incentive "$inc" --bound-only -q | grep '^bound:')
        row=$(echo "$line" | sed -nE "s#$pattern#\1,\2,\3,\4,\5,\6,\7,\8,\9#p")
        [ -n "$row" ] || { echo "fig9_fidelity: cannot parse: $line" >&2; exit 1; }
        echo "$mass,$drag,$tilt,$inc,$row" >> "$bounds"
      done
    done
  done
done
echo "wrote $bounds"

"$plan" landing --tf 22 --multi-start --check -q -o "$out/landing_tf22.csv" | tee "$out/landing_tf22_multistart.txt" | grep -E '^multi-start|^arrival|^check'
"$plan" landing --tf 22 --free-fall -q -o "$out/landing_tf22_free_fall_forced.csv" | grep -E '^energy_J|^arrival'
rc=0
"$plan" landing --tf 22 --mass 1.631 --multi-start -q > "$out/landing_light_tf22.txt" 2>&1 || rc=$?
echo "light drone, tf = 22 s: exit $rc, $(grep -E '^multi-start' "$out/landing_light_tf22.txt")"
