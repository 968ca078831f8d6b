#!/usr/bin/env bash
# deploy.container_kube_play BUILD_DIR WORK_DIR [--secure | --run-mission-secure]: the whole mission
# in containers under podman kube play (or, with --run-mission-secure, deploy/containers/run-mission.sh).
#   1. deploy/containers/build-image.sh --prebuilt BUILD_DIR -t localhost/ecoflight:ctest (the base
#      image and its debootstrap rootfs are made once and cached; later runs reuse the layers);
#   2. deploy/k8s/kube-play.sh on a network of its own: exit code 0 means every service's container
#      ended with 0 (the plant, monitor, regulator and mission by themselves, the optimizer and the
#      discovery server on SIGTERM);
#   3. the mission's report: outcome landed, touchdown within 0.5 m of the pad, vertical speed at
#      most 0.5 m/s (report.md's Touchdown table, and the mission's stdout line);
#   4. nothing is left: no container, pod, volume (of any ConfigMap or claim that was played) or network.
# --secure (deploy.container_kube_play_secure, docs/security.md): the manifest is secure_manifest.py's
# rendering of ecoflight.yaml with fresh credentials (deploy/security/make-pki.sh into WORK_DIR);
# every service's log must also say "DDS-Security on ... /var/lib/ecoflight/security/<service>/".
# The credentials (and kube-play.yaml, which holds them decoded) are deleted at the end.
# --run-mission-secure (deploy.container_run_mission_secure): step 2 is run-mission.sh --secure
# --discovery multicast with such credentials (one container per service, each with its own
# identity directory), with the same checks; nothing of NAME (containers, NAME-net) may be left.
# Exit 77 (SKIP) where podman is not installed.
set -uo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
BUILD_DIR=${1:?usage: container_kube_play.sh BUILD_DIR WORK_DIR}
WORK=${2:?usage: container_kube_play.sh BUILD_DIR WORK_DIR [--secure | --run-mission-secure]}
SECURE=0
RUNNER=kube-play
case "${3:-}" in
  "") ;;
  --secure) SECURE=1 ;;
  --run-mission-secure) SECURE=1; RUNNER=run-mission ;;
  *) echo "usage: container_kube_play.sh BUILD_DIR WORK_DIR [--secure | --run-mission-secure]"; exit 2 ;;
esac
IMAGE=localhost/ecoflight:ctest
NET=ecoflight-ctest-$$
[ $RUNNER = run-mission ] && NET=ecoflight-ctest-$$-net   # run-mission.sh --name ecoflight-ctest-$$
SERVICES=(plant energy_monitor cruise_regulator mission trajectory_optimizer)

if ! command -v podman >/dev/null 2>&1; then
  echo "SKIP: podman is not installed (apt-get install podman runc netavark aardvark-dns catatonit debootstrap; .ci/run does)"
  exit 77
fi
. "$ROOT/deploy/containers/common.sh"   # CONTAINERS_CONF, the cache directory
# Installed but unable to work here (e.g. in a chroot without /sys or cgroups): a skip that says
# why, not a failure of ecoflight. Everything after this check that fails is a failure.
if ! info=$(podman info --format '{{.Host.OCIRuntime.Name}} {{.Host.NetworkBackend}}' 2>&1); then
  echo "SKIP: podman cannot run on this machine: $(printf '%s' "$info" | tail -1)"
  exit 77
fi
step() { echo "[container-test $(date +%H:%M:%S)] $*"; }
die() { echo "FAIL: $*"; exit 1; }

rm -rf "$WORK/kube" "$WORK/pki"
mkdir -p "$WORK"
MANIFEST=$ROOT/deploy/k8s/ecoflight.yaml
if [ $SECURE -eq 1 ]; then
  "$ROOT/deploy/security/make-pki.sh" "$WORK/pki" > /dev/null || die "make-pki.sh failed"
  if [ $RUNNER = kube-play ]; then
    MANIFEST=$WORK/pki/ecoflight-secure.yaml
    "$ROOT/deploy/k8s/secure_manifest.py" "$WORK/pki" > "$MANIFEST" || die "secure_manifest.py failed"
  fi
fi
T0=$SECONDS
step "image $IMAGE from the binaries in $BUILD_DIR (base image cache: $ECOFLIGHT_CACHE_DIR)"
"$ROOT/deploy/containers/build-image.sh" --prebuilt "$BUILD_DIR" -t "$IMAGE" > "$WORK/build-image.log" 2>&1 ||
  { tail -30 "$WORK/build-image.log"; die "build-image.sh failed (log: $WORK/build-image.log)"; }
grep -E '^\[(base-image|build-image)\]' "$WORK/build-image.log"
T1=$SECONDS

if [ $RUNNER = kube-play ]; then
  step "podman kube play of $MANIFEST on network $NET"
  "$ROOT/deploy/k8s/kube-play.sh" -f "$MANIFEST" --image "$IMAGE" --network "$NET" --timeout 900 -o "$WORK/kube"
else
  step "run-mission.sh --secure $WORK/pki --discovery multicast on network $NET"
  "$ROOT/deploy/containers/run-mission.sh" --image "$IMAGE" --name "ecoflight-ctest-$$" --secure "$WORK/pki" \
    --discovery multicast -o "$WORK/kube"
fi
rc=$?
T2=$SECONDS
[ $rc -eq 0 ] || die "$RUNNER.sh exited with $rc (40 + N: service N failed; logs in $WORK/kube/logs)"

REPORT=$WORK/kube/report/report.md
[ -f "$REPORT" ] || die "no report ($REPORT)"
outcome=$(sed -n 's/.*Outcome: \*\*\([a-z-]*\)\*\*.*/\1/p' "$REPORT" | head -1)
[ "$outcome" = landed ] || die "outcome '$outcome', expected landed"
# | position error from the pad | 0.003 m | <= 0.5 m (met) |
err=$(awk -F'|' '/^\| position error from the pad/ { gsub(/[ m]/, "", $3); print $3 }' "$REPORT")
vz=$(awk -F'|' '/^\| vertical speed/ { gsub(/[ m\/s]/, "", $3); print $3 }' "$REPORT")
[ -n "$err" ] && [ -n "$vz" ] || die "no Touchdown table in $REPORT"
awk -v e="$err" -v v="$vz" 'BEGIN { exit !(e <= 0.5 && v <= 0.5 && v >= 0) }' ||
  die "touchdown $err m from the pad at $vz m/s (limits 0.5 m, 0.5 m/s)"
line=$(grep -h '^touchdown:' "$WORK/kube/logs/mission.out" 2>/dev/null) || die "the mission printed no touchdown line"
echo "$line"
awk -v l="$line" 'BEGIN { split(l, f, " "); exit !(f[2] + 0 <= 0.5 && f[7] + 0 <= 0.5) }' || die "stdout: $line"

# Every service left its log (their exit codes were checked by kube-play.sh: exit 0 above means all 0).
for svc in "${SERVICES[@]}"; do
  [ -f "$WORK/kube/logs/$svc.log" ] || die "no log of $svc"
  if [ $SECURE -eq 1 ]; then
    grep -q "\[$svc\] DDS-Security on: .* with /var/lib/ecoflight/security/$svc/\$" "$WORK/kube/logs/$svc.log" ||
      die "$svc did not run secured as itself (no 'DDS-Security on ... /var/lib/ecoflight/security/$svc/' in its log)"
  else
    grep -q "DDS-Security on" "$WORK/kube/logs/$svc.log" && die "$svc ran secured in the unsecured manifest"
  fi
done
[ $SECURE -eq 1 ] && step "every service secured as itself (DDS-Security on ... /var/lib/ecoflight/security/<service>/)"

if [ $RUNNER = kube-play ]; then
  left=$(podman ps -a --filter label=app.kubernetes.io/part-of=ecoflight --format '{{.Names}}')
else
  left=$(podman ps -a --filter "name=^ecoflight-ctest-$$-" --format '{{.Names}}')
fi
[ -z "$left" ] || die "containers left behind: $left"
podman network exists "$NET" && die "network $NET left behind"
if [ $RUNNER = kube-play ]; then
  played=$(/usr/bin/python3 -c '
import sys, yaml
print(" ".join(d["metadata"]["name"] for d in yaml.safe_load_all(open(sys.argv[1]))
               if d and d.get("kind") in ("ConfigMap", "PersistentVolumeClaim")))' "$WORK/kube/kube-play.yaml") ||
    die "cannot read $WORK/kube/kube-play.yaml"
  for v in $played; do podman volume exists "$v" && die "volume $v left behind"; done
fi
[ $SECURE -eq 1 ] && rm -rf "$WORK/pki" "$WORK/kube/kube-play.yaml"   # private keys
step "ok: landed $err m from the pad at $vz m/s; image $((T1 - T0)) s, $RUNNER run $((T2 - T1)) s, total $((SECONDS - T0)) s"
exit 0
