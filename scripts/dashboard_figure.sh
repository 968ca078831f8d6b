#!/usr/bin/env bash
# docs/figures/dashboard.png: the whole mission (ecoflight-launch --bridge) watched live by the
# dashboard page in headless Chromium (tests/web/dashboard_screenshot.mjs), shot once the vehicle
# has landed. Also run by scripts/make-figures.sh.
#   scripts/dashboard_figure.sh [OUT_PNG]   (port: $ECOFLIGHT_BRIDGE_PORT or 18766)
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${ECOFLIGHT_BUILD_DIR:-$ROOT/build}
OUT=${1:-$ROOT/docs/figures/dashboard.png}
PORT=${ECOFLIGHT_BRIDGE_PORT:-18766}
"$ROOT/scripts/setup-web.sh" --browser
tmp=$(mktemp -d)
"$ROOT/deploy/local/ecoflight-launch" -b "$BUILD" -o "$tmp/mission" --bridge "$PORT" > "$tmp/launch.out" 2>&1 &
launch=$!
trap 'kill $launch 2>/dev/null || true; rm -rf "$tmp"' EXIT
node "$ROOT/tests/web/dashboard_screenshot.mjs" --url "http://127.0.0.1:$PORT/" --out "$OUT" --min-points 200 \
  --until-phase MISSION_LANDED --timeout 180
wait $launch
echo "dashboard screenshot: $OUT" >&2
