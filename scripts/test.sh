#!/usr/bin/env bash
# Build, then run the whole test suite under CTest.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$ROOT/scripts/setup.sh"
cd "${ECOFLIGHT_BUILD_DIR:-$ROOT/build}"
exec ctest --output-on-failure --parallel "$(nproc)" --timeout 600 "$@"
