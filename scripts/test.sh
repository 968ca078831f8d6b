#!/usr/bin/env bash
# Build, then run the whole test suite under CTest.
# Tests labelled `extended` (slow duplicates of a path the suite already flies, e.g. the secured
# mission with one container per service) run only with ECOFLIGHT_TEST_EXTENDED=1, to keep one CI
# run within its time budget; `ctest -L extended` in the build directory runs them alone.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$ROOT/scripts/setup.sh"
cd "${ECOFLIGHT_BUILD_DIR:-$ROOT/build}"
EXCLUDE=(-LE extended)
[ "${ECOFLIGHT_TEST_EXTENDED:-0}" = 1 ] && EXCLUDE=()
exec ctest --output-on-failure --parallel "$(nproc)" --timeout 600 "${EXCLUDE[@]}" "$@"
