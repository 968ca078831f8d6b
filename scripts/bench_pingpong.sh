#!/usr/bin/env bash
# The transport floor under the lockstep (docs/performance.md, "Ping-pong floor"): two processes
# bounce one PlantState with ecoflight's QoS (tests/bench/dds_pingpong.cpp), for every lever:
# best effort and reliable, data-sharing auto and off, listener / WaitSet / spin wait; then
# Cyclone DDS' own ddsperf ping/pong (K256: 256-byte keyed samples, reliable) on the same machine.
#   scripts/bench_pingpong.sh [BUILD_DIR] [ROUND_TRIPS (20000)]
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${1:-${ECOFLIGHT_BUILD_DIR:-$ROOT/build}}
N=${2:-20000}
B=$BUILD/tests/ecoflight_bench_pingpong
[ -x "$B" ] || { echo "bench_pingpong.sh: $B is missing (build with ECOFLIGHT_BUILD_BENCHMARKS=ON)" >&2; exit 2; }
domain=${ECOFLIGHT_BENCH_DOMAIN:-97}
for qos in telemetry command; do
  for ds in auto off; do
    for wait in listener waitset spin; do
      prefix="pp_$$_${qos}_${ds}_${wait}/"
      "$B" pong --qos "$qos" --data-sharing "$ds" --wait "$wait" --domain "$domain" --prefix "$prefix" &
      pong=$!
      "$B" ping --qos "$qos" --data-sharing "$ds" --wait "$wait" --domain "$domain" --prefix "$prefix" -n "$N" || echo "ping failed ($qos, $ds, $wait)"
      wait $pong || true
    done
  done
done
if command -v ddsperf >/dev/null; then
  # ddsperf prints one line per second; the last ping line is the steady state.
  ddsperf -D 8 -T K256 pong > /dev/null 2>&1 &
  pong=$!
  ddsperf -D 6 -T K256 ping 2>&1 | grep "size 256 mean" | tail -1 | sed 's/^/cyclone ddsperf K256 reliable, round trip (cnt = per second): /'
  wait $pong || true
fi
