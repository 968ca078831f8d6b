#!/usr/bin/env bash
# The cost of a client killed with kill -9 mid-solve to the next request (issue 9, docs/performance.md):
# client A asks for an N = 500 take-off, client B for an N = 50 landing while A's is solved; A is
# killed mid-solve. Prints the gap between the service's reply to A and its start of B's solve (the
# old global wait for every reader's acknowledgement made it the 5 s --ack-timeout), and B's
# request->reply latency.
#
#   tests/bench/kill_client_stall.sh [BUILD_DIR] [--domain D]
set -euo pipefail
BUILD=${1:-build}
DOMAIN=$((190 + $$ % 30))
[[ ${2:-} == --domain ]] && DOMAIN=$3
BIN=$BUILD/services/trajectory_optimizer
WORK=$(mktemp -d /tmp/kill_client.XXXXXX)
export ECOFLIGHT_DOMAIN_ID=$DOMAIN ECOFLIGHT_TOPIC_PREFIX="kc$$/" ECOFLIGHT_VEHICLE_ID=1
export FASTRTPS_DEFAULT_PROFILES_FILE=${FASTRTPS_DEFAULT_PROFILES_FILE:-$(dirname "$0")/../../deploy/containers/fastdds-udp.xml}
"$BIN/ecoflight-trajectory-optimizer" >"$WORK/service.log" 2>&1 &
SERVICE=$!
trap 'kill $SERVICE 2>/dev/null || true; wait $SERVICE 2>/dev/null || true' EXIT
wait_log() { for _ in $(seq 3000); do grep -q "$1" "$WORK/service.log" && return 0; sleep 0.02; done; echo "timeout waiting for '$1'" >&2; exit 1; }
wait_log serving
"$BIN/ecoflight-plan-client" takeoff --tf 22 -N 500 --request-id 8001 --timeout 300 -q >"$WORK/a.out" 2>&1 &
A=$!
wait_log "solving request 8001"
"$BIN/ecoflight-plan-client" landing -N 50 --request-id 8002 --timeout 300 -q >"$WORK/b.out" 2>&1 &
B=$!
wait_log "received request 8002"
kill -9 $A
wait $B || true
secs() { grep -m1 "$1" "$WORK/service.log" | cut -c12-23 | awk -F: '{print $1 * 3600 + $2 * 60 + $3}'; }
t_reply=$(secs "request 8001 (vehicle 1): ")
t_next=$(secs "solving request 8002")
echo "gap reply(8001 dead) -> solving(8002): $(awk -v a="$t_reply" -v b="$t_next" 'BEGIN { printf "%.3f", b - a }') s;" \
  "client B: $(grep -m1 '^status' "$WORK/b.out"), $(grep -m1 '^round_trip_s' "$WORK/b.out"); logs in $WORK"
