#!/usr/bin/env bash
# Flies the whole secured mission N times in a row on one domain (deploy/local/ecoflight-launch
# --secure) and counts what docs/security.md ("A Fast DDS 2.9 flaw") reports: the runs that
# landed, and the runs that needed a remedy for an endpoint pair that never connected (a second
# readiness-probe round, an energy-state reader or a plan-request writer made again).
#   deploy/security/repeat-mission.sh [BUILD_DIR (build)] [N (10)] [WORK_DIR (a temporary one)]
# Exit code: 0 when every run landed, 1 otherwise.
set -uo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
BUILD=${1:-${ECOFLIGHT_BUILD_DIR:-$ROOT/build}}
N=${2:-10}
WORK=${3:-$(mktemp -d /tmp/ecoflight-secure-repeat.XXXXXX)}
mkdir -p "$WORK"
export ECOFLIGHT_DOMAIN_ID=${ECOFLIGHT_DOMAIN_ID:-231} ECOFLIGHT_TOPIC_PREFIX="secrepeat_$$/"
landed=0 remedied=0
for i in $(seq 1 "$N"); do
  t0=$SECONDS
  "$ROOT/deploy/local/ecoflight-launch" -b "$BUILD" -o "$WORK/run$i" --secure --security-dir "$WORK/pki" \
    > "$WORK/run$i.out" 2> "$WORK/run$i.err"
  rc=$?
  remedies=$(cat "$WORK/run$i.err" "$WORK/run$i/logs/mission.log" 2>/dev/null |
    grep -c -E "readiness probe [0-9]+:|making (it|the writer) again")
  grep -q '^outcome,landed$' "$WORK/run$i/report/summary.csv" 2>/dev/null && landed=$((landed + 1))
  [ "$remedies" -gt 0 ] && remedied=$((remedied + 1))
  echo "run $i: exit $rc in $((SECONDS - t0)) s, $remedies remedies"
done
echo "$landed of $N secured missions landed; $remedied needed a remedy; logs in $WORK"
[ "$landed" -eq "$N" ]
