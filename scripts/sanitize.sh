#!/usr/bin/env bash
# Sanitizer builds (docs/reliability.md, "Sanitizers"): configures the CMake preset (asan:
# AddressSanitizer + UndefinedBehaviorSanitizer in build-asan/; tsan: ThreadSanitizer in
# build-tsan/), builds it and runs ctest with the options and suppressions of tests/sanitizers/.
# A finding fails its test (halt_on_error). The rest of the arguments go to ctest, e.g.
#   scripts/sanitize.sh asan -L unit            # the unit tests only
#   scripts/sanitize.sh tsan -R 'PlantCore|Lockstep'
# `fuzz` uses scripts/fuzz.sh's clang build (build-fuzz/, ASan + UBSan on every target it builds;
# run fuzz.sh first): no second build, but no DDS code (fastcdr does not compile with clang in
# C++20), so only tests without DDS. CI runs it that way.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
KIND=${1:-}
case "$KIND" in
  asan | tsan | fuzz) shift ;;
  *) echo "usage: $0 asan|tsan|fuzz [ctest arguments]" >&2; exit 2 ;;
esac
SUPP="$ROOT/tests/sanitizers"
BUILD="$ROOT/build-$KIND"
JOBS=${ECOFLIGHT_JOBS:-2}

t0=$(date +%s)
mkdir -p "$BUILD"
if [ "$KIND" = fuzz ]; then
  [ -f "$BUILD/build.ninja" ] || { echo "sanitize: $BUILD is not configured: run scripts/fuzz.sh first" >&2; exit 1; }
else
  (cd "$ROOT" && cmake --preset "$KIND" >"$BUILD/configure.log" 2>&1) || { cat "$BUILD/configure.log" >&2; exit 1; }
fi
# ECOFLIGHT_SANITIZE_TARGETS: build only these (and what they need), e.g. for a CI subset.
ninja -C "$BUILD" -j "$JOBS" ${ECOFLIGHT_SANITIZE_TARGETS:-}
echo "sanitize: $KIND build $(($(date +%s) - t0)) s" >&2

# Options for every process the tests start (the services inherit the environment).
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$SUPP/ubsan.supp"
if [ "$KIND" != tsan ]; then
  # detect_leaks: LeakSanitizer at exit; lsan.supp lists third-party leaks.
  # new_delete_type_mismatch=0: Debian's Fast DDS 2.9 deletes every DataReader's
  # StatisticsReaderImpl (64 bytes) through its 56-byte base class inside libfastrtps
  # (RTPSReader::~RTPSReader), so every process that deletes a reader aborted; ASan cannot suppress
  # that report by library, only switch the check off (for our code too: gcc's -Wdelete-non-virtual-dtor
  # in -Wall covers ours at compile time).
  export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1:new_delete_type_mismatch=0:print_suppressions=0"
  export LSAN_OPTIONS="suppressions=$SUPP/lsan.supp:print_suppressions=0"
else
  export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:history_size=4:suppressions=$SUPP/tsan.supp:print_suppressions=0"
fi
t1=$(date +%s)
cd "$BUILD"
set +e
ctest --output-on-failure --parallel "$JOBS" --timeout 1800 "$@"
rc=$?
set -e
echo "sanitize: $KIND ctest $(($(date +%s) - t1)) s (exit $rc)" >&2
exit $rc
