#!/usr/bin/env bash
# kube-play.sh: flies the mission of deploy/k8s/ecoflight.yaml under `podman kube play` on this
# machine, waits for it (kube play in podman 4.3 cannot), collects the report and the logs, and
# removes every pod, volume and network it made (docs/deployment.md, "Kubernetes").
#
#  1. kube_play_compat.py rewrites the manifests for podman 4.3 (each Job -> its Pod; the discovery
#     server's Deployment -> a Pod named after its Service, so the Service's name resolves; each
#     pod its own copy of every ConfigMap volume, which podman rewrites in place for every pod that
#     mounts it; Secrets -> ConfigMaps). A manifest without the Discovery Server (the secured one
#     of secure_manifest.py) is played without it;
#  2. `podman kube play --replace --network NET` on a bridge network with DNS (aardvark-dns). Pods
#     start in file order; the plant's init container (ecoflight-status --wait ...) holds its pod
#     until the other services' heartbeats say they are up, so kube play returns once it flies;
#  3. waits for the one-shot containers (plant, energy monitor, cruise regulator, mission) to exit
#     (podman inspect: pod inspect shows no exit codes), failing fast on a non-zero code;
#  4. copies the mission's report out of its container, saves each container's log, stops the
#     long-running pods (their exit codes must be 0 too), `podman kube down`, removes the volumes
#     (kube down keeps them) and the network.
#
# Exit code: 0 when every service ended with 0; 40 + N when service N failed first (1 plant,
# 2 energy_monitor, 3 cruise_regulator, 4 mission, 5 trajectory_optimizer, 6 discovery server);
# 4 when kube play failed or the run did not end within --timeout; 2 bad usage; 3 no podman.
set -uo pipefail
K8S_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
. "$K8S_DIR/../containers/common.sh"
ECOFLIGHT_LOG_TAG=kube-play

MANIFEST=$K8S_DIR/ecoflight.yaml
OUT=""
NET=ecoflight-kube
TIMEOUT=900
SETS=()
usage() {
  sed -n '2,20p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
  cat <<EOF

usage: kube-play.sh [-f MANIFEST] [-c CONFIG] [-o OUT] [--image IMAGE] [--network NET] [--timeout S] [--set CM.KEY=VALUE]
  -f FILE          manifests (default deploy/k8s/ecoflight.yaml)
  -c FILE          play this mission config instead of the ConfigMap's copy of deploy/config/mission.yaml
  -o DIR           report/, logs/ and kube-play.yaml (what was played); default build/results/kube-<time>
  --image IMAGE    image of every container (default \$ECOFLIGHT_IMAGE or localhost/ecoflight:latest)
  --network NET    podman network (default ecoflight-kube; made, and removed at the end, unless it exists)
  --timeout S      seconds for the whole run (default 900)
  --set CM.KEY=V   override a ConfigMap entry, e.g. ecoflight-env.ECOFLIGHT_DOMAIN_ID=7 (repeatable)
EOF
}
while [ $# -gt 0 ]; do
  case "$1" in
    -f) MANIFEST=$2; shift 2 ;;
    -o|--out) OUT=$2; shift 2 ;;
    --image) ECOFLIGHT_IMAGE=$2; shift 2 ;;
    --network) NET=$2; shift 2 ;;
    --timeout) TIMEOUT=$2; shift 2 ;;
    --set) SETS+=(--set "$2"); shift 2 ;;
    -c|--config) SETS+=(--set-file "ecoflight-config.mission.yaml=$2"); shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) clog "unknown argument '$1'"; usage >&2; exit 2 ;;
  esac
done
require_podman
[ -f "$MANIFEST" ] || { clog "no manifest '$MANIFEST'"; exit 2; }
podman image exists "$ECOFLIGHT_IMAGE" || { clog "no image $ECOFLIGHT_IMAGE: run deploy/containers/build-image.sh"; exit 2; }
OUT=${OUT:-${ECOFLIGHT_BUILD_DIR:-$ECOFLIGHT_ROOT/build}/results/kube-$(date +%Y%m%d-%H%M%S)}
mkdir -p "$OUT/logs"
PLAY=$OUT/kube-play.yaml
/usr/bin/python3 "$K8S_DIR/kube_play_compat.py" "$MANIFEST" --image "$ECOFLIGHT_IMAGE" "${SETS[@]}" > "$PLAY" ||
  { clog "kube_play_compat.py failed"; exit 2; }

# Services by the component label that the manifests put on every container.
declare -A COMPONENT=([plant]=plant [energy_monitor]=energy-monitor [cruise_regulator]=cruise-regulator
                      [mission]=mission [trajectory_optimizer]=trajectory-optimizer [discovery]=discovery-server)
declare -A INDEX=([plant]=1 [energy_monitor]=2 [cruise_regulator]=3 [mission]=4 [trajectory_optimizer]=5 [discovery]=6)
ONE_SHOT=(plant energy_monitor cruise_regulator mission)
LONG=(trajectory_optimizer discovery)
# A long-running service that the manifest does not have is not waited for: the secured manifest
# (secure_manifest.py) has no Discovery Server. Every one-shot service must be there.
in_play=" $(/usr/bin/python3 - "$PLAY" <<'EOF'
import sys, yaml
print(" ".join(sorted({d["metadata"].get("labels", {}).get("app.kubernetes.io/component", "")
                       for d in yaml.safe_load_all(open(sys.argv[1])) if d and d.get("kind") in ("Pod", "Deployment")})))
EOF
) "
for svc in "${ONE_SHOT[@]}"; do
  [[ "$in_play" == *" ${COMPONENT[$svc]} "* ]] || { clog "the manifest has no $svc (component ${COMPONENT[$svc]})"; exit 2; }
done
kept=()
for svc in "${LONG[@]}"; do
  if [[ "$in_play" == *" ${COMPONENT[$svc]} "* ]]; then kept+=("$svc")
  else clog "no $svc in the manifest: not waited for"; unset "COMPONENT[$svc]"; fi
done
LONG=("${kept[@]}")
declare -A CTR=()
find_containers() {
  local svc
  for svc in "${!COMPONENT[@]}"; do
    CTR[$svc]=$(podman ps -a --filter "label=app.kubernetes.io/part-of=ecoflight" \
                  --filter "label=app.kubernetes.io/component=${COMPONENT[$svc]}" --format '{{.Names}}' | head -1)
  done
}
code() { podman inspect "${CTR[$1]}" --format '{{.State.ExitCode}}' 2>/dev/null; }
state() { podman inspect "${CTR[$1]}" --format '{{.State.Status}}' 2>/dev/null; }
volumes_of_play() {  # the named volumes kube play made: PersistentVolumeClaims and ConfigMap volumes
  /usr/bin/python3 - "$PLAY" <<'EOF'
import sys, yaml
for d in yaml.safe_load_all(open(sys.argv[1])):
    if d and d.get("kind") in ("PersistentVolumeClaim", "ConfigMap"):
        print(d["metadata"]["name"])
EOF
}
collected=0
made_net=0
collect() {
  [ $collected -eq 1 ] && return
  collected=1
  local svc
  if [ -n "${CTR[mission]:-}" ]; then
    rm -rf "$OUT/report"
    mkdir -p "$OUT/report"
    podman cp "${CTR[mission]}:/var/lib/ecoflight/report/." "$OUT/report/" 2>/dev/null ||
      clog "no report in ${CTR[mission]}"
  fi
  for svc in "${!CTR[@]}"; do
    [ -n "${CTR[$svc]}" ] || continue
    podman logs "${CTR[$svc]}" > "$OUT/logs/$svc.out" 2> "$OUT/logs/$svc.log" || true
    [ -s "$OUT/logs/$svc.out" ] || rm -f "$OUT/logs/$svc.out"
  done
}
teardown() {
  collect
  podman kube down "$PLAY" >/dev/null 2>&1
  local v
  for v in $(volumes_of_play); do podman volume rm -f "$v" >/dev/null 2>&1; done
  [ $made_net -eq 1 ] && podman network rm -f "$NET" >/dev/null 2>&1
}
fail() {
  clog "$1 failed (exit code $(code "$1")); last lines of its log:"
  podman logs --tail 5 "${CTR[$1]}" 2>&1 | sed 's/^/    /' >&2
  teardown
  exit $((40 + INDEX[$1]))
}
interrupted=0
trap 'interrupted=1' INT TERM

t0=$(now_s)
# A stale run of the same manifests (an interrupted one): its pods go with --replace, its report
# volume must go too, or the mission's last report would survive into this run.
podman kube down "$PLAY" >/dev/null 2>&1
for v in $(volumes_of_play); do podman volume rm -f "$v" >/dev/null 2>&1; done
if ! podman network exists "$NET"; then
  podman network create "$NET" >/dev/null 2>&1 || { clog "cannot create network $NET"; exit 2; }
  made_net=1
fi
clog "podman kube play --replace --network $NET $PLAY"
if ! podman kube play --replace --network "$NET" "$PLAY" > "$OUT/logs/kube-play.log" 2>&1; then
  clog "kube play failed:"; tail -5 "$OUT/logs/kube-play.log" >&2
  find_containers; teardown; exit 4
fi
t_play=$(now_s)
find_containers
for svc in "${!COMPONENT[@]}"; do
  [ -n "${CTR[$svc]}" ] || { clog "no container for $svc"; teardown; exit 4; }
done
clog "played in $(elapsed "$t0" "$t_play") s (the plant's init container saw every heartbeat); flying"

declare -A DONE=()
deadline=$((SECONDS + TIMEOUT))
while :; do
  [ $interrupted -eq 1 ] && { clog "interrupted"; teardown; exit 130; }
  pending=0
  for svc in "${ONE_SHOT[@]}"; do
    [ -n "${DONE[$svc]+x}" ] && continue
    if [ "$(state "$svc")" = exited ]; then
      DONE[$svc]=$(code "$svc")
      clog "$svc exited with code ${DONE[$svc]}"
      [ "${DONE[$svc]}" = 0 ] || fail "$svc"
    else
      pending=1
    fi
  done
  for svc in "${LONG[@]}"; do
    # restartPolicy Always: a crash shows as a restart, or as exited with a non-zero code.
    [ "$(podman inspect "${CTR[$svc]}" --format '{{.RestartCount}}' 2>/dev/null || echo 0)" = 0 ] || fail "$svc"
  done
  [ $pending -eq 0 ] && break
  [ $SECONDS -ge $deadline ] && { clog "the run did not end within $TIMEOUT s"; teardown; exit 4; }
  sleep 0.5
done
t_flight=$(now_s)
collect
for svc in "${LONG[@]}"; do
  podman stop -t 10 "${CTR[$svc]}" >/dev/null 2>&1
  rc=$(code "$svc")
  [ "$rc" = 0 ] || { collected=0; fail "$svc"; }
done
teardown
t_end=$(now_s)
[ -f "$OUT/logs/mission.out" ] && grep -E '^touchdown:' "$OUT/logs/mission.out" >&2
clog "done in $(elapsed "$t0" "$t_end") s (kube play $(elapsed "$t0" "$t_play") s, flight $(elapsed "$t_play" "$t_flight") s," \
     "teardown $(elapsed "$t_flight" "$t_end") s); report in $OUT/report, logs in $OUT/logs"
exit 0
