#!/usr/bin/env bash
# deploy.container_kube_play BUILD_DIR WORK_DIR: the whole mission in containers under podman kube play.
#   1. deploy/containers/build-image.sh --prebuilt BUILD_DIR -t localhost/ecoflight:ctest (the base
#      image and its debootstrap rootfs are made once and cached; later runs reuse the layers);
#   2. deploy/k8s/kube-play.sh on a network of its own: exit code 0 means every service's container
#      ended with 0 (the plant, monitor, regulator and mission by themselves, the optimizer and the
#      discovery server on SIGTERM);
#   3. the mission's report: outcome landed, touchdown within 0.5 m of the pad, vertical speed at
#      most 0.5 m/s (report.md's Touchdown table, and the mission's stdout line);
#   4. nothing is left: no container, pod, volume or network of the run.
# Exit 77 (SKIP) where podman is not installed.
set -uo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
BUILD_DIR=${1:?usage: container_kube_play.sh BUILD_DIR WORK_DIR}
WORK=${2:?usage: container_kube_play.sh BUILD_DIR WORK_DIR}
IMAGE=localhost/ecoflight:ctest
NET=ecoflight-ctest-$$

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

rm -rf "$WORK/kube"
mkdir -p "$WORK"
T0=$SECONDS
step "image $IMAGE from the binaries in $BUILD_DIR (base image cache: $ECOFLIGHT_CACHE_DIR)"
"$ROOT/deploy/containers/build-image.sh" --prebuilt "$BUILD_DIR" -t "$IMAGE" > "$WORK/build-image.log" 2>&1 ||
  { tail -30 "$WORK/build-image.log"; die "build-image.sh failed (log: $WORK/build-image.log)"; }
grep -E '^\[(base-image|build-image)\]' "$WORK/build-image.log"
T1=$SECONDS

step "podman kube play of deploy/k8s/ecoflight.yaml on network $NET"
"$ROOT/deploy/k8s/kube-play.sh" --image "$IMAGE" --network "$NET" --timeout 900 -o "$WORK/kube"
rc=$?
T2=$SECONDS
[ $rc -eq 0 ] || die "kube-play.sh exited with $rc (40 + N: service N failed; logs in $WORK/kube/logs)"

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
for svc in plant energy_monitor cruise_regulator mission trajectory_optimizer; do
  [ -f "$WORK/kube/logs/$svc.log" ] || die "no log of $svc"
done

left=$(podman ps -a --filter label=app.kubernetes.io/part-of=ecoflight --format '{{.Names}}')
[ -z "$left" ] || die "containers left behind: $left"
podman network exists "$NET" && die "network $NET left behind"
for v in ecoflight-config ecoflight-report; do podman volume exists "$v" && die "volume $v left behind"; done
step "ok: landed $err m from the pad at $vz m/s; image $((T1 - T0)) s, kube play run $((T2 - T1)) s, total $((SECONDS - T0)) s"
exit 0
