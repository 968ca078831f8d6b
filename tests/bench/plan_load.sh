#!/usr/bin/env bash
# Load benchmark of the trajectory service (issue 9, docs/performance.md "Trajectory service under
# load"): one ecoflight-trajectory-optimizer, then for every N and M, M concurrent
# ecoflight-plan-client processes (landing, -N N, five horizons 20..24 s in turn), all started at
# once. Prints per (N, M): replies OK, wall time of the batch (first client started -> last one
# done), requests/s = M / that wall time, and p50 / p99 / max of the clients' request->reply
# latency (round_trip_s: first send of the request to its reply, so queueing is included).
#
#   tests/bench/plan_load.sh [BUILD_DIR] [--nodes "50 500"] [--clients "1 10 50"] [--domain D]
#
# Not a test: it asserts nothing but exits 1 if any client failed. One optimizer solves serially,
# so requests/s is bounded by 1 / solve time; the numbers depend on the machine's load.
set -euo pipefail
BUILD=${1:-build}
[[ $# -gt 0 ]] && shift
NODES="50 500"
CLIENTS="1 10 50"
DOMAIN=$((150 + $$ % 40))
while [[ $# -gt 0 ]]; do
  case "$1" in
    --nodes) NODES=$2; shift 2 ;;
    --clients) CLIENTS=$2; shift 2 ;;
    --domain) DOMAIN=$2; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
BIN=$BUILD/services/trajectory_optimizer
[[ -x $BIN/ecoflight-trajectory-optimizer && -x $BIN/ecoflight-plan-client ]] || { echo "no binaries in $BIN" >&2; exit 2; }
WORK=$(mktemp -d /tmp/plan_load.XXXXXX)
export ECOFLIGHT_DOMAIN_ID=$DOMAIN ECOFLIGHT_TOPIC_PREFIX="load$$/" ECOFLIGHT_VEHICLE_ID=1
# UDP only by default: with shared memory, some of 50 clients started at once never matched the
# service (docs/performance.md). FASTRTPS_DEFAULT_PROFILES_FILE= (empty) runs the default transports.
export FASTRTPS_DEFAULT_PROFILES_FILE=${FASTRTPS_DEFAULT_PROFILES_FILE-$(cd "$(dirname "$0")/../.." && pwd)/deploy/containers/fastdds-udp.xml}
[[ -z $FASTRTPS_DEFAULT_PROFILES_FILE ]] && unset FASTRTPS_DEFAULT_PROFILES_FILE
"$BIN/ecoflight-trajectory-optimizer" >"$WORK/service.log" 2>&1 &
SERVICE=$!
trap 'kill $SERVICE 2>/dev/null || true; wait $SERVICE 2>/dev/null || true' EXIT
for _ in $(seq 100); do grep -q "serving" "$WORK/service.log" && break; sleep 0.1; done
echo "# profile ${FASTRTPS_DEFAULT_PROFILES_FILE:-default transports}; $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg) at the start; work dir $WORK"
printf '%-5s %-4s %-6s %-10s %-10s %-10s %-10s %-10s\n' N M ok wall_s req_per_s p50_s p99_s max_s
failed=0
for n in $NODES; do
  for m in $CLIENTS; do
    dir=$WORK/n${n}_m$m
    mkdir -p "$dir"
    t0=$(date +%s.%N)
    pids=()
    for i in $(seq 1 "$m"); do
      "$BIN/ecoflight-plan-client" landing -N "$n" --tf $((20 + i % 5)) --request-id $((n * 1000 + m * 100 + i)) \
        --timeout 600 -q >"$dir/c$i.out" 2>&1 &
      pids+=($!)
    done
    for p in "${pids[@]}"; do wait "$p" || true; done
    t1=$(date +%s.%N)
    ok=$(grep -l '^status: OK' "$dir"/c*.out | wc -l)
    [[ $ok -eq $m ]] || failed=1
    grep -h '^round_trip_s:' "$dir"/c*.out | awk '{print $2}' | sort -g >"$dir/latency.txt"
    awk -v m="$m" -v ok="$ok" -v n="$n" -v t0="$t0" -v t1="$t1" '
      { v[NR] = $1 }
      END {
        k = NR; wall = t1 - t0
        p50 = v[int(0.50 * k + 0.999999)]; p99 = v[int(0.99 * k + 0.999999)]
        printf "%-5d %-4d %-6s %-10.2f %-10.2f %-10.3f %-10.3f %-10.3f\n", n, m, ok "/" m, wall, m / wall, p50, p99, v[k]
      }' "$dir/latency.txt"
  done
done
echo "# load average $(cut -d' ' -f1-3 /proc/loadavg) at the end; solves: $(grep -c '] solving request' "$WORK/service.log")"
exit $failed
