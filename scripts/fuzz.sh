#!/usr/bin/env bash
# Bad input, fuzzed (docs/reliability.md): builds the libFuzzer targets of tests/fuzz with clang
# (ASan + UBSan + coverage, in build-fuzz/) and runs each for SECONDS (default 60) from its
# committed corpus, then prints executions and time per target. A failed invariant, a crash or a
# leak stops that target: its input is saved as build-fuzz/findings/<target>/crash-* and the script
# exits 1. New inputs libFuzzer finds go to build-fuzz/corpus/<target> (the committed corpus is
# only read; copy what is worth keeping into tests/fuzz/corpus/<target>).
#   scripts/fuzz.sh [SECONDS] [TARGET...]
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
SECONDS_PER_TARGET=${1:-60}
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(fuzz_config fuzz_trajectory_request fuzz_problem_flags fuzz_plant_commands)
BUILD=${ECOFLIGHT_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}
JOBS=${ECOFLIGHT_JOBS:-2}

launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
t0=$(date +%s)
mkdir -p "$BUILD"
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
  -DECOFLIGHT_FUZZ=ON -DECOFLIGHT_BUILD_BENCHMARKS=OFF "${launcher[@]}" >"$BUILD/configure.log" 2>&1 ||
  { cat "$BUILD/configure.log" >&2; exit 1; }
ninja -C "$BUILD" -j "$JOBS" "${TARGETS[@]}"
echo "fuzz: build $(($(date +%s) - t0)) s" >&2

status=0
summary=()
for t in "${TARGETS[@]}"; do
  corpus="$BUILD/corpus/$t"
  findings="$BUILD/findings/$t"
  mkdir -p "$corpus" "$findings"
  log="$BUILD/$t.log"
  start=$(date +%s.%N)
  set +e
  # -rss_limit_mb: the optimizer's set-up allocates; 2 GB is far above any input's need.
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$BUILD/tests/fuzz/$t" -max_total_time="$SECONDS_PER_TARGET" -timeout=30 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$findings/" "$corpus" "$ROOT/tests/fuzz/corpus/$t" >"$log" 2>&1
  rc=$?
  set -e
  elapsed=$(echo "$(date +%s.%N) - $start" | bc)
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | head -1 | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo "?")
  ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo "?")
  units=$(find "$corpus" -type f | wc -l)
  line=$(printf '%-26s %s  %10s execs  %7.1f s  %8s exec/s  cov %s  ft %s  corpus +%s' "$t" \
    "$([ $rc -eq 0 ] && echo ok || echo FAIL)" "$execs" "$elapsed" \
    "$([ "$execs" != "?" ] && echo "$execs / $elapsed" | bc || echo "?")" "$cov" "$ft" "$units")
  summary+=("$line")
  if [ $rc -ne 0 ]; then
    status=1
    echo "fuzz: $t failed (exit $rc); the end of $log:" >&2
    tail -40 "$log" >&2
  fi
done
echo "fuzz: total $(($(date +%s) - t0)) s"
printf '%s\n' "${summary[@]}"
exit $status
