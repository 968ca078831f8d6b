#!/usr/bin/env bash
# run-mission.sh: the whole mission with one container per service on a podman bridge network
# (docs/deployment.md, "Containers"). The containerised counterpart of deploy/local/ecoflight-launch.
#
# A private bridge network NAME-net (aardvark-dns resolves container names on it); a Fast DDS
# Discovery Server container NAME-discovery; the trajectory optimizer, energy monitor, cruise
# regulator and mission as DDS clients of it (ROS_DISCOVERY_SERVER=NAME-discovery:11811), with the
# image's UDP-only transport profile (each container has its own /dev/shm, see fastdds-udp.xml).
# When their heartbeats say they are up (ecoflight-status, exec'd in the mission container), the
# plant starts and drives the run. Every container is removed at the end (unless --keep).
#
# Exit code: 0 when every service ended normally; 40 + N when service N failed first (1 plant,
# 2 energy_monitor, 3 cruise_regulator, 4 mission, 5 trajectory_optimizer, 6 discovery server; its
# own exit code is printed); 4 when a service did not come up; 2 bad usage; 3 no podman; 130 interrupted.
#
# --secure DIR: DDS-Security (docs/security.md). Each container gets only its own identity,
# DIR/<service>/ (deploy/security/make-pki.sh DIR), mounted read-only at
# /var/lib/ecoflight/security/<service>, and ECOFLIGHT_SECURITY_DIR=/var/lib/ecoflight/security. The Discovery
# Server has no identity (fast-discovery-server is not secured here), so --secure needs
# --discovery multicast.
set -uo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"
ECOFLIGHT_LOG_TAG=containers

CONFIG=$ECOFLIGHT_ROOT/deploy/config/mission.yaml
OUT=""
NAME=ecoflight-$$
DISCOVERY=server
KEEP=0
READY_TIMEOUT=90
SECURE_DIR=""
usage() {
  sed -n '2,15p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
  cat <<EOF

usage: run-mission.sh [-c CONFIG] [-o OUT] [--image IMAGE] [--name NAME] [--discovery server|multicast] [--keep]
  -c, --config FILE      config of every service, mounted read-only (default: deploy/config/mission.yaml)
  -o, --out DIR          logs/ (one per container) and report/ (the mission's); default build/results/containers-<time>
  --image IMAGE          default \$ECOFLIGHT_IMAGE or localhost/ecoflight:latest (build-image.sh)
  --name NAME            prefix of the network and container names (default ecoflight-<pid>)
  --discovery MODE       server (default): a Discovery Server container; multicast: Fast DDS' simple discovery
  --ready-timeout S      seconds to wait for the heartbeats (default 90)
  --keep                 leave the stopped containers and the network (for podman logs / inspect)
  --secure DIR           DDS-Security with the credentials in DIR (deploy/security/make-pki.sh DIR); needs --discovery multicast
Environment: ECOFLIGHT_DOMAIN_ID, ECOFLIGHT_TOPIC_PREFIX, ECOFLIGHT_VEHICLE_ID, ECOFLIGHT_LOG_LEVEL reach every container.
EOF
}
while [ $# -gt 0 ]; do
  case "$1" in
    -c|--config) CONFIG=$2; shift 2 ;;
    -o|--out) OUT=$2; shift 2 ;;
    --image) ECOFLIGHT_IMAGE=$2; shift 2 ;;
    --name) NAME=$2; shift 2 ;;
    --discovery) DISCOVERY=$2; shift 2 ;;
    --ready-timeout) READY_TIMEOUT=$2; shift 2 ;;
    --keep) KEEP=1; shift ;;
    --secure) SECURE_DIR=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) clog "unknown argument '$1'"; usage >&2; exit 2 ;;
  esac
done
require_podman
[ -f "$CONFIG" ] || { clog "no config file '$CONFIG'"; exit 2; }
case "$DISCOVERY" in server|multicast) ;; *) clog "--discovery is server or multicast"; exit 2 ;; esac
if [ -n "$SECURE_DIR" ]; then
  [ "$DISCOVERY" = multicast ] || { clog "--secure needs --discovery multicast (the Discovery Server has no DDS-Security identity)"; exit 2; }
  for svc in plant energy_monitor cruise_regulator mission trajectory_optimizer status; do
    [ -s "$SECURE_DIR/$svc/permissions.p7s" ] || { clog "no credentials for $svc in $SECURE_DIR: run deploy/security/make-pki.sh $SECURE_DIR"; exit 2; }
  done
  SECURE_DIR=$(cd "$SECURE_DIR" && pwd)
fi
podman image exists "$ECOFLIGHT_IMAGE" || { clog "no image $ECOFLIGHT_IMAGE: run deploy/containers/build-image.sh"; exit 2; }
OUT=${OUT:-${ECOFLIGHT_BUILD_DIR:-$ECOFLIGHT_ROOT/build}/results/containers-$(date +%Y%m%d-%H%M%S)}
mkdir -p "$OUT/logs" "$OUT/report"
OUT=$(cd "$OUT" && pwd)
CONFIG=$(cd "$(dirname "$CONFIG")" && pwd)/$(basename "$CONFIG")

NET=$NAME-net
CFG_IN=/etc/ecoflight/mission.yaml
declare -A CMD=(
  [discovery]="ecoflight-discovery-server 11811"
  [trajectory_optimizer]="ecoflight-trajectory-optimizer -c $CFG_IN"
  [energy_monitor]="ecoflight-energy-monitor -c $CFG_IN"
  [cruise_regulator]="ecoflight-cruise-regulator -c $CFG_IN"
  [mission]="ecoflight-mission -c $CFG_IN --report-dir /var/lib/ecoflight/report"
  [plant]="ecoflight-plant -c $CFG_IN"
)
declare -A INDEX=([plant]=1 [energy_monitor]=2 [cruise_regulator]=3 [mission]=4 [trajectory_optimizer]=5 [discovery]=6)
ENV=(-e "ECOFLIGHT_TOPIC_PREFIX=${ECOFLIGHT_TOPIC_PREFIX-}")
for v in ECOFLIGHT_DOMAIN_ID ECOFLIGHT_VEHICLE_ID ECOFLIGHT_LOG_LEVEL; do
  [ -n "${!v:-}" ] && ENV+=(-e "$v=${!v}")
done
[ "$DISCOVERY" = server ] && ENV+=(-e "ROS_DISCOVERY_SERVER=$NAME-discovery:11811")
[ -n "$SECURE_DIR" ] && ENV+=(-e "ECOFLIGHT_SECURITY_DIR=/var/lib/ecoflight/security")
STARTED=()
# The identities a container may read: its service's; the mission's also the readiness tool's
# (ecoflight-status runs in it).
identity_mounts() {
  [ -n "$SECURE_DIR" ] || return 0
  local id
  for id in "$@"; do printf -- '-v\n%s\n' "$SECURE_DIR/$id:/var/lib/ecoflight/security/$id:ro"; done
}

start() {  # start SERVICE: a detached container NAME-SERVICE on the network
  local svc=$1 ids=("$1")
  [ "$svc" = mission ] && ids+=(status)
  local sec=()
  [ "$svc" != discovery ] && mapfile -t sec < <(identity_mounts "${ids[@]}")
  # The services handle SIGTERM themselves; `exec` keeps each one PID 1 of its container.
  if ! podman run -d --name "$NAME-$svc" --network "$NET" --hostname "$svc" "${ENV[@]}" "${sec[@]}" \
         -v "$CONFIG:$CFG_IN:ro" -v "$OUT/report:/var/lib/ecoflight/report" \
         "$ECOFLIGHT_IMAGE" sh -c "exec ${CMD[$svc]}" >/dev/null; then
    clog "$svc: podman run failed"; return 1
  fi
  STARTED+=("$svc")
  clog "$svc: container $NAME-$svc"
}
state() { podman inspect "$NAME-$1" --format '{{.State.Status}}' 2>/dev/null; }
code() { podman inspect "$NAME-$1" --format '{{.State.ExitCode}}' 2>/dev/null; }
save_logs() {
  local svc
  for svc in "${STARTED[@]}"; do
    podman logs "$NAME-$svc" > "$OUT/logs/$svc.out" 2> "$OUT/logs/$svc.log" || true
    [ -s "$OUT/logs/$svc.out" ] || rm -f "$OUT/logs/$svc.out"
  done
}
teardown() {
  local svc names=()
  for svc in "${STARTED[@]}"; do names+=("$NAME-$svc"); done
  [ ${#names[@]} -gt 0 ] && podman stop -t 10 "${names[@]}" >/dev/null 2>&1
  save_logs
  if [ $KEEP -eq 0 ]; then
    [ ${#names[@]} -gt 0 ] && podman rm -f "${names[@]}" >/dev/null 2>&1
    podman network rm -f "$NET" >/dev/null 2>&1
  fi
}
fail() {  # fail SERVICE: report, tear down, exit 40 + N
  clog "$1 failed (exit code $(code "$1")); last lines of its log:"
  podman logs --tail 5 "$NAME-$1" 2>&1 | sed 's/^/    /' >&2
  teardown
  exit $((40 + INDEX[$1]))
}
interrupted=0
trap 'interrupted=1' INT TERM

t0=$(now_s)
podman network create "$NET" >/dev/null || { clog "cannot create network $NET"; exit 2; }
clog "network $NET, discovery: $DISCOVERY, image $ECOFLIGHT_IMAGE, output $OUT"
SERVICES=(trajectory_optimizer energy_monitor cruise_regulator mission)
[ "$DISCOVERY" = server ] && { start discovery || { teardown; exit 46; }; }
for svc in "${SERVICES[@]}"; do start "$svc" || { teardown; exit $((40 + INDEX[$svc])); }; done

clog "waiting for the heartbeats of ${SERVICES[*]}"
podman exec "$NAME-mission" ecoflight-status -c "$CFG_IN" --wait "$(IFS=,; echo "${SERVICES[*]}")" \
  --timeout "$READY_TIMEOUT" -q > "$OUT/logs/ready.log" 2>&1 &
ready_pid=$!
while kill -0 $ready_pid 2>/dev/null; do
  [ $interrupted -eq 1 ] && { kill $ready_pid 2>/dev/null; teardown; exit 130; }
  for svc in "${STARTED[@]}"; do
    [ "$(state "$svc")" = running ] || { kill $ready_pid 2>/dev/null; wait $ready_pid 2>/dev/null; fail "$svc"; }
  done
  sleep 0.5
done
wait $ready_pid || { clog "not up within ${READY_TIMEOUT} s:"; cat "$OUT/logs/ready.log" >&2; teardown; exit 4; }
t_ready=$(now_s)
clog "all up after $(elapsed "$t0" "$t_ready") s; starting the plant"
start plant || { teardown; exit 41; }

# Supervise: the plant ends the run; the monitor, regulator and mission follow it by themselves;
# the optimizer and the discovery server are stopped afterwards. The first failure tears down.
ONE_SHOT=(plant energy_monitor cruise_regulator mission)
declare -A DONE=()
plant_end=0
while :; do
  [ $interrupted -eq 1 ] && { clog "interrupted"; teardown; exit 130; }
  for svc in "${STARTED[@]}"; do
    [ -n "${DONE[$svc]+x}" ] && continue
    [ "$(state "$svc")" = exited ] || continue
    rc=$(code "$svc")
    DONE[$svc]=$rc
    clog "$svc exited with code $rc"
    [ "$rc" = 0 ] || fail "$svc"
    [ "$svc" = plant ] && plant_end=$SECONDS
  done
  pending=0
  for svc in "${ONE_SHOT[@]}"; do [ -z "${DONE[$svc]+x}" ] && pending=1; done
  [ $pending -eq 0 ] && break
  if [ $plant_end -gt 0 ] && [ $((SECONDS - plant_end)) -gt 30 ]; then
    for svc in "${ONE_SHOT[@]}"; do
      [ -z "${DONE[$svc]+x}" ] && { clog "$svc did not end within 30 s of the plant"; fail "$svc"; }
    done
  fi
  sleep 0.5
done
t_flight=$(now_s)
# The long-running ones: SIGTERM, and they must end with 0.
LONG=(trajectory_optimizer)
[ "$DISCOVERY" = server ] && LONG+=(discovery)
for svc in "${LONG[@]}"; do
  podman stop -t 10 "$NAME-$svc" >/dev/null 2>&1
  rc=$(code "$svc")
  [ "$rc" = 0 ] || fail "$svc"
done
teardown
t_end=$(now_s)
podman_mission_out=$OUT/logs/mission.out
[ -f "$podman_mission_out" ] && grep -E '^touchdown:' "$podman_mission_out" >&2
clog "done in $(elapsed "$t0" "$t_end") s (start-up $(elapsed "$t0" "$t_ready") s, flight $(elapsed "$t_ready" "$t_flight") s," \
     "teardown $(elapsed "$t_flight" "$t_end") s); report in $OUT/report, logs in $OUT/logs"
exit 0
