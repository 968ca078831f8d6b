#!/usr/bin/env bash
# Regenerates every figure under docs/figures/ from the repository's own tools.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${ECOFLIGHT_BUILD_DIR:-$ROOT/build}
"$ROOT/scripts/setup.sh"
dpkg-query -W -f='${Status}' python3-matplotlib 2>/dev/null | grep -q "install ok installed" ||
  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-matplotlib >&2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$BUILD/services/ecoflight-epm" --from 0.25 --to 25 --step 0.25 > "$tmp/epm.csv" 2> "$tmp/optima.txt"
/usr/bin/python3 "$ROOT/scripts/plot_epm.py" "$tmp/epm.csv" "$ROOT/docs/figures" "$tmp/optima.txt"
"$ROOT/scripts/cosim_fig7.sh" "$BUILD"
# Figs. 9-10 (docs/results.md, issue 13): the bounds, the multi-start landings and the Fig. 10 sweep
# into docs/results, about 10 minutes; ECOFLIGHT_FIGURES_OPTIMIZER=0 plots the committed ones.
if [ "${ECOFLIGHT_FIGURES_OPTIMIZER:-1}" = 1 ]; then
  "$ROOT/scripts/fig9_fidelity.sh" "$BUILD" "$ROOT/docs/results"
  "$ROOT/scripts/fig10_sweep.sh" "$BUILD" "$ROOT/docs/results"
fi
/usr/bin/python3 "$ROOT/scripts/plot_trajectories.py" "$ROOT/docs/results" "$ROOT/docs/figures"  # Figs. 8-10
# The whole mission (docs/mission.md): flown by the services, rendered from its report.
"$ROOT/deploy/local/ecoflight-launch" -b "$BUILD" -o "$tmp/mission" > "$tmp/mission.out"
/usr/bin/python3 "$ROOT/scripts/plot_mission.py" "$tmp/mission/report" "$ROOT/docs/figures" mission_
# The live view (docs/tooling.md): the dashboard page in headless Chromium during a mission.
"$ROOT/scripts/dashboard_figure.sh" "$ROOT/docs/figures/dashboard.png"
# Beyond the paper (docs/beyond.md): the wind sweeps, about 15 minutes together.
if [ "${ECOFLIGHT_FIGURES_WIND:-1}" = 1 ]; then
  "$ROOT/scripts/wind_sweep.sh" "$BUILD" "$tmp/wind"        # docs/figures/wind_regulation.png
  "$ROOT/scripts/landing_sweep.sh" "$BUILD" "$tmp/landing"  # docs/figures/landing_wind.png
fi
echo "figures written to docs/figures/" >&2
