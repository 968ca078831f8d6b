#!/usr/bin/env bash
# The live view's extras (docs/tooling.md): Node.js and npm (Debian's, when the machine has no
# npm), Debian's Chromium with --browser (the dashboard test), and the npm packages of
# services/foxglove_bridge/web (uPlot, for the dashboard page) and tests/web
# (@foxglove/ws-protocol, ws, playwright-core: the bridge's tests), exactly as their
# package-lock.json files pin them. Run by scripts/test.sh; the bridge itself needs none of it.
#   scripts/setup-web.sh [--browser]
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BROWSER=0
[ "${1:-}" = --browser ] && BROWSER=1

wanted=()
# Debian's nodejs and npm only where no npm is there (a machine may have another Node.js build).
command -v npm >/dev/null || wanted+=(nodejs npm)
[ $BROWSER -eq 1 ] && wanted+=(chromium)
[ ${#wanted[@]} -eq 0 ] || "$ROOT/scripts/apt-install.sh" "the live view" "${wanted[@]}"
for d in services/foxglove_bridge/web tests/web; do
  stamp=$ROOT/$d/node_modules/.package-lock.json
  # npm ci only when node_modules is missing or older than the lock file.
  if [ ! -f "$stamp" ] || [ "$ROOT/$d/package-lock.json" -nt "$stamp" ]; then
    echo "ecoflight: npm ci in $d" >&2
    (cd "$ROOT/$d" && npm ci --no-audit --no-fund --loglevel=error >&2)
  fi
done
