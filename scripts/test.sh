#!/usr/bin/env bash
# Build, then run the whole test suite under CTest.
# Tests labelled `extended` (slow duplicates of a path the suite already flies, e.g. the secured
# mission with one container per service) run only with ECOFLIGHT_TEST_EXTENDED=1, to keep one CI
# run within its time budget; `ctest -L extended` in the build directory runs them alone.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$ROOT/scripts/setup.sh"
# Node, Chromium and the npm packages of the Foxglove bridge's tests. A failure here is reported,
# and the suite still runs: the bridge's web tests then fail and say what is missing.
"$ROOT/scripts/setup-web.sh" --browser || echo "test.sh: scripts/setup-web.sh failed: the tests of the live view will fail" >&2
cd "${ECOFLIGHT_BUILD_DIR:-$ROOT/build}"
EXCLUDE=(-LE extended)
[ "${ECOFLIGHT_TEST_EXTENDED:-0}" = 1 ] && EXCLUDE=()
exec ctest --output-on-failure --parallel "$(nproc)" --timeout 600 "${EXCLUDE[@]}" "$@"
