#!/usr/bin/env bash
# deploy/local/ecoflight-launch's exit codes: bad usage 2, a service that does not come up 4, a
# failed service 40 + its number (here the mission, 4: its config is refused by MissionCore).
# usage: launcher.sh SOURCE_DIR BUILD_DIR
set -uo pipefail
SRC=$1
BUILD=$2
L=$SRC/deploy/local/ecoflight-launch
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export ECOFLIGHT_DOMAIN_ID=$((150 + $$ % 50)) ECOFLIGHT_TOPIC_PREFIX="launcher_$$/"
fail=0
expect() {  # expect CODE DESCRIPTION COMMAND...
  local want=$1 what=$2; shift 2
  local t0=$SECONDS
  "$@" > "$work/out.txt" 2> "$work/err.txt"
  local rc=$?
  if [ "$rc" -eq "$want" ]; then
    echo "ok: $what: exit $rc in $((SECONDS - t0)) s"
  else
    echo "FAIL: $what: exit $rc, expected $want"; cat "$work/err.txt"; fail=1
  fi
}
expect 2 "no such config" "$L" -b "$BUILD" -c /nonexistent.yaml -o "$work/a"
expect 2 "unknown flag" "$L" -b "$BUILD" --bogus
# A config every service accepts but the mission refuses (its tick, 1/30 s, is no multiple of 10 ms).
sed 's/^cruise_regulator:/mission:\n  rate_hz: 30\ncruise_regulator:/' "$SRC/deploy/config/mission.yaml" > "$work/bad_mission.yaml"
expect 44 "the mission fails at start" "$L" -b "$BUILD" -c "$work/bad_mission.yaml" -o "$work/b"
grep -q "mission exited with code 3" "$work/err.txt" || { echo "FAIL: the launcher did not name the mission's exit code"; cat "$work/err.txt"; fail=1; }
[ -s "$work/b/logs/mission.log" ] || { echo "FAIL: no mission log"; fail=1; }
grep -q "mission.rate_hz" "$work/b/logs/mission.log" || { echo "FAIL: the mission's log does not name the key"; fail=1; }
# The optimizer is said to run elsewhere, but nothing runs it: not ready in time.
expect 4 "a skipped service that nobody runs" "$L" -b "$BUILD" --skip trajectory_optimizer --ready-timeout 3 -o "$work/c"
grep -q "trajectory_optimizer (no heartbeat)" "$work/err.txt" || { echo "FAIL: readiness did not name the missing service"; cat "$work/err.txt"; fail=1; }
# Nothing is left running.
sleep 0.5
if pgrep -f "launcher_$$/" > /dev/null || pgrep -f "$work" > /dev/null; then echo "FAIL: processes left"; pgrep -af "$work"; fail=1; fi
exit $fail
