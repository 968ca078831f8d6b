#!/usr/bin/env bash
# The whole delivery mission with deploy/local/ecoflight-launch, once without and once with
# --secure (the launcher makes the credentials with deploy/security/make-pki.sh into the run's
# directory): both land, every service of the secured run says it ran with DDS-Security, and the
# reports' totals (summary.csv without its wall-clock rows, phases.csv) are identical: lockstep is
# deterministic, and security changes only how the samples travel.
# usage: secure_mission.sh SOURCE_DIR BUILD_DIR WORK_DIR
set -uo pipefail
SRC=$1
BUILD=$2
WORK=$3/mission-$$
L=$SRC/deploy/local/ecoflight-launch
rm -rf "$WORK"
mkdir -p "$WORK"
export ECOFLIGHT_DOMAIN_ID=$((225 + 5)) ECOFLIGHT_TOPIC_PREFIX="secmission_$$/"
unset ECOFLIGHT_SECURITY_DIR ECOFLIGHT_SECURITY_IDENTITY
fail=0
# The secured mission gets a second attempt, announced as such, when the first one fails: Fast DDS
# 2.9.1 with DDS-Security now and then never matches one endpoint pair (docs/security.md, "A Fast
# DDS 2.9 flaw"; the run then ends with a timeout and an exit code, never a hang). Both attempts
# failing, or a landed run with other totals, fails the test.
for mode in plain secure; do
  args=()
  [ $mode = secure ] && args=(--secure --security-dir "$WORK/pki")
  for attempt in 1 2; do
    t0=$SECONDS
    rm -rf "$WORK/$mode"
    "$L" -b "$BUILD" -o "$WORK/$mode" "${args[@]}" > "$WORK/$mode.out" 2> "$WORK/$mode.err"
    rc=$?
    echo "$mode (attempt $attempt): exit $rc in $((SECONDS - t0)) s; $(grep -h 'throughput:' "$WORK/$mode/logs/plant.log" 2>/dev/null | sed 's/.*throughput: //')"
    [ $rc -eq 0 ] || [ $mode = plain ] || [ $attempt -eq 2 ] || {
      echo "KNOWN FLAW: the secured mission failed (exit $rc); the last lines of its logs, then a second attempt:"
      for f in "$WORK/$mode"/logs/*.log; do echo "--- $f (last lines)"; tail -4 "$f"; done
      continue
    }
    break
  done
  if [ $rc -ne 0 ]; then
    echo "FAIL: the $mode mission exited $rc"; tail -40 "$WORK/$mode.err"; fail=1
    for f in "$WORK/$mode"/logs/*.log; do echo "--- $f (last lines)"; tail -6 "$f"; done
  fi
  grep -q '^outcome,landed$' "$WORK/$mode/report/summary.csv" 2>/dev/null || { echo "FAIL: the $mode mission did not land"; fail=1; }
done
[ -s "$WORK/pki/plant/permissions.p7s" ] || { echo "FAIL: the launcher made no credentials in $WORK/pki"; fail=1; }
for svc in plant energy_monitor cruise_regulator mission trajectory_optimizer; do
  grep -q "DDS-Security on: .*/$svc/" "$WORK/secure/logs/$svc.log" || { echo "FAIL: $svc did not run secured as '$svc'"; fail=1; }
  if grep -q "DDS-Security on" "$WORK/plain/logs/$svc.log"; then echo "FAIL: $svc ran secured in the plain run"; fail=1; fi
done
strip() { grep -v -E '_wall_s,' "$1"; }  # wall-clock rows differ from run to run
if ! diff <(strip "$WORK/plain/report/summary.csv") <(strip "$WORK/secure/report/summary.csv"); then
  echo "FAIL: the secured mission's summary differs"; fail=1
fi
if ! diff "$WORK/plain/report/phases.csv" "$WORK/secure/report/phases.csv"; then echo "FAIL: the phases differ"; fail=1; fi
grep -E '^(plant_energy_eq28_J|monitor_energy_eq28_J|touchdown_position_error_m),' "$WORK/secure/report/summary.csv"
[ $fail -eq 0 ] && { echo "ok: the secured mission landed with the same totals"; rm -rf "$WORK"; }
exit $fail
