#!/usr/bin/env bash
# bench-security.sh: the cost of DDS-Security (docs/performance.md, "DDS-Security overhead").
#
#   deploy/security/bench-security.sh [BUILD_DIR] [RUNS]      (default: build, 3)
#
# Alternates unsecured and secured runs (so that both see the same machine), RUNS times each:
#   - lockstep: scripts/bench_cosim.sh BUILD_DIR 100 (plant, energy monitor, regulator; 10,000
#     steps): the plant's "throughput:" line;
#   - request-reply: ecoflight-plan-client landing -N 50 and -N 500 against one running
#     ecoflight-trajectory-optimizer: the client's round_trip_s (request written -> reply taken) and
#     solve_time_s (the service's), and the client's whole wall time (start, discovery and the
#     PKI-DH handshake included).
# The credentials are made into BUILD_DIR/security when missing. Domain 231 (ECOFLIGHT_DOMAIN_ID
# overrides), a private topic prefix.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
BUILD=$(cd "${1:-${ECOFLIGHT_BUILD_DIR:-$ROOT/build}}" && pwd)
RUNS=${2:-3}
SEC=$BUILD/security
[ -s "$SEC/plant/permissions.p7s" ] || "$ROOT/deploy/security/make-pki.sh" "$SEC" > /dev/null
export ECOFLIGHT_DOMAIN_ID=${ECOFLIGHT_DOMAIN_ID:-231}
unset ECOFLIGHT_SECURITY_IDENTITY
T=$BUILD/services/trajectory_optimizer
with() {  # with plain|secure COMMAND...: runs it without or with ECOFLIGHT_SECURITY_DIR
  local mode=$1; shift
  if [ "$mode" = secure ]; then ECOFLIGHT_SECURITY_DIR=$SEC "$@"; else env -u ECOFLIGHT_SECURITY_DIR "$@"; fi
}
echo "load: $(cut -d' ' -f1-3 /proc/loadavg)"
for i in $(seq "$RUNS"); do
  for mode in plain secure; do
    echo "$mode lockstep: $(with $mode "$ROOT/scripts/bench_cosim.sh" "$BUILD" 100 | sed 's/.*throughput: //')"
  done
done
for mode in plain secure; do
  export ECOFLIGHT_TOPIC_PREFIX="secbench_$$_$mode/"
  with $mode "$T/ecoflight-trajectory-optimizer" > "$BUILD/bench-security-optimizer-$mode.log" 2>&1 &
  opt=$!
  for n in 50 500; do
    for i in $(seq "$RUNS"); do
      t0=$(date +%s.%N)
      out=$(with $mode "$T/ecoflight-plan-client" landing -N "$n" -q 2>&1)
      t1=$(date +%s.%N)
      echo "$mode N=$n: $(printf '%s\n' "$out" | grep -E '^(solve_time_s|round_trip_s):' | tr '\n' ' ')client_wall_s: $(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f", b - a }')"
    done
  done
  kill -TERM $opt
  wait $opt || true
done
echo "load: $(cut -d' ' -f1-3 /proc/loadavg)"
