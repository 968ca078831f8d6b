#!/usr/bin/env bash
# The main job: build, then print the cruise EPM curve (CSV on stdout, optima on stderr).
# Extra arguments go to ecoflight-epm (try --help).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$ROOT/scripts/setup.sh"
exec "${ECOFLIGHT_BUILD_DIR:-$ROOT/build}/services/ecoflight-epm" "$@"
