#!/usr/bin/env bash
# sweep.sh: Monte Carlo sweep of whole missions over payload mass x wind-gust seed, one pod per
# mission under `podman kube play`, up to P pods at once (docs/deployment.md, "Monte Carlo sweep").
#
# Each mission: sweep.py renders its config (deploy/config/mission.yaml + drone.payload.mass_kg +
# the plant.wind gust model with gust_seed N) and its ConfigMap + Job (sweep-mission.yaml), on its
# own DDS domain (ECOFLIGHT_DOMAIN_ID = --domain-base + index) with its own Discovery Server in the
# pod; kube_play_compat.py turns the Job into a Pod; kube play starts it; the pod ends by itself
# when the flight does. Then its report, logs and exit codes go to OUT/runs/<mission>/, its pod and
# volume are removed, and the next mission starts. At the end sweep.py aggregates OUT/sweep.md,
# OUT/sweep.csv and OUT/sweep.png; OUT/summary.txt has the parameters and wall times.
#
# Exit code: 0 when every mission produced a report (landed or not: the outcome is a result);
# 1 when one did not (its logs are in OUT/runs/<mission>/logs); 2 bad usage; 3 no podman.
set -uo pipefail
K8S_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
. "$K8S_DIR/../containers/common.sh"
ECOFLIGHT_LOG_TAG=sweep

MASSES=0.3,0.5
SEEDS=1,2,3
PARALLEL=2
OUT=""
DOMAIN_BASE=20
TIMEOUT=1200
GUST=()
BASE_CONFIG=$ECOFLIGHT_ROOT/deploy/config/mission.yaml
usage() {
  sed -n '2,16p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
  cat <<EOF

usage: sweep.sh [-c CONFIG] [--masses LIST] [--seeds LIST] [-j P] [-o OUT] [--image IMAGE] [--gust KEY=VALUE]...
  -c CONFIG         the base config of every mission (default deploy/config/mission.yaml)
  --masses LIST     payload masses [kg], comma-separated (default $MASSES)
  --seeds LIST      gust seeds, comma-separated (default $SEEDS)
  -j, --parallel P  missions at once (default $PARALLEL)
  -o DIR            output (default build/results/sweep-<time>)
  --image IMAGE     default \$ECOFLIGHT_IMAGE or localhost/ecoflight:latest
  --gust KEY=VALUE  another plant.wind setting, e.g. --gust gust_amplitude_mps=3 (repeatable)
  --domain-base D   DDS domain of the first mission (default $DOMAIN_BASE)
  --timeout S       seconds one mission may take (default $TIMEOUT)
EOF
}
while [ $# -gt 0 ]; do
  case "$1" in
    --masses) MASSES=$2; shift 2 ;;
    -c|--config) BASE_CONFIG=$2; shift 2 ;;
    --seeds) SEEDS=$2; shift 2 ;;
    -j|--parallel) PARALLEL=$2; shift 2 ;;
    -o|--out) OUT=$2; shift 2 ;;
    --image) ECOFLIGHT_IMAGE=$2; shift 2 ;;
    --gust) GUST+=(--gust "$2"); shift 2 ;;
    --domain-base) DOMAIN_BASE=$2; shift 2 ;;
    --timeout) TIMEOUT=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) clog "unknown argument '$1'"; usage >&2; exit 2 ;;
  esac
done
require_podman
[[ "$PARALLEL" =~ ^[1-9][0-9]*$ ]] || { clog "--parallel wants a positive integer"; exit 2; }
podman image exists "$ECOFLIGHT_IMAGE" || { clog "no image $ECOFLIGHT_IMAGE: run deploy/containers/build-image.sh"; exit 2; }
OUT=${OUT:-${ECOFLIGHT_BUILD_DIR:-$ECOFLIGHT_ROOT/build}/results/sweep-$(date +%Y%m%d-%H%M%S)}
mkdir -p "$OUT/runs"
OUT=$(cd "$OUT" && pwd)
NET=ecoflight-sweep-$$
HOST_CONFIG_TOOL=${ECOFLIGHT_BUILD_DIR:-$ECOFLIGHT_ROOT/build}/services/ecoflight-config

# --- render every mission ---------------------------------------------------------------------------
MISSIONS=()
i=0
IFS=, read -r -a mass_list <<< "$MASSES"
IFS=, read -r -a seed_list <<< "$SEEDS"
for m in "${mass_list[@]}"; do
  for s in "${seed_list[@]}"; do
    id=$(awk -v m="$m" -v s="$s" 'BEGIN { printf "p%03d-s%d", m * 100 + 0.5, s }')
    dir=$OUT/runs/$id
    rm -rf "$dir"
    mkdir -p "$dir/logs" "$dir/report"
    domain=$((DOMAIN_BASE + i))
    /usr/bin/python3 "$K8S_DIR/sweep.py" render --mission "$id" --mass "$m" --seed "$s" --domain "$domain" \
      --base-config "$BASE_CONFIG" "${GUST[@]}" -o "$dir" || { clog "$id: render failed"; exit 2; }
    if [ -x "$HOST_CONFIG_TOOL" ]; then
      "$HOST_CONFIG_TOOL" check "$dir/config.yaml" >/dev/null || { clog "$id: invalid config $dir/config.yaml"; exit 2; }
    fi
    /usr/bin/python3 "$K8S_DIR/kube_play_compat.py" "$dir/job.yaml" --image "$ECOFLIGHT_IMAGE" > "$dir/play.yaml" || exit 2
    printf '{"mission": "%s", "mass": %s, "seed": %s, "domain": %s}\n' "$id" "$m" "$s" "$domain" > "$dir/meta.json"
    MISSIONS+=("$id")
    i=$((i + 1))
  done
done

CONTAINERS=(discovery-server trajectory-optimizer energy-monitor cruise-regulator mission plant)
run_one() {  # run_one ID: play, wait, collect, remove. Exit 0 when the mission left a report.
  local id=$1 dir=$OUT/runs/$1 pod=ecoflight-sweep-$1 c t0 t1 all rc codes="" ok=1
  t0=$(now_s)
  if ! podman kube play --replace --network "$NET" "$dir/play.yaml" > "$dir/logs/kube-play.log" 2>&1; then
    clog "$id: kube play failed (see $dir/logs/kube-play.log)"
    podman kube down "$dir/play.yaml" >/dev/null 2>&1
    return 1
  fi
  local deadline=$((SECONDS + TIMEOUT))
  while :; do
    all=1
    for c in "${CONTAINERS[@]}"; do
      [ "$(podman inspect "$pod-$c" --format '{{.State.Status}}' 2>/dev/null)" = exited ] || { all=0; break; }
    done
    [ $all -eq 1 ] && break
    if [ $SECONDS -ge $deadline ]; then clog "$id: not finished within $TIMEOUT s"; ok=0; break; fi
    sleep 1
  done
  t1=$(now_s)
  for c in "${CONTAINERS[@]}"; do
    rc=$(podman inspect "$pod-$c" --format '{{.State.ExitCode}}' 2>/dev/null || echo "?")
    codes="$codes${codes:+ }$c=$rc"
    podman logs "$pod-$c" > "$dir/logs/$c.out" 2> "$dir/logs/$c.log" || true
    [ -s "$dir/logs/$c.out" ] || rm -f "$dir/logs/$c.out"
  done
  podman cp "$pod-mission:/var/lib/ecoflight/report/." "$dir/report/" 2>/dev/null || ok=0
  podman kube down "$dir/play.yaml" >/dev/null 2>&1
  podman volume rm -f "$pod" >/dev/null 2>&1  # the ConfigMap's volume (kube down keeps it)
  /usr/bin/python3 - "$dir/meta.json" "$(elapsed "$t0" "$t1")" "$codes" <<'EOF'
import json, sys
p, wall, codes = sys.argv[1], float(sys.argv[2]), sys.argv[3]
m = json.load(open(p)); m["wall_s"] = wall; m["exit_codes"] = codes
json.dump(m, open(p, "w"))
EOF
  local td
  td=$(grep -h '^touchdown:' "$dir/logs/mission.out" 2>/dev/null || echo "no touchdown line")
  clog "$id: $(elapsed "$t0" "$t1") s, exit codes: $codes; $td"
  [ $ok -eq 1 ] && [ -f "$dir/report/report.md" ]
}

cleanup() {
  local id
  for id in "${MISSIONS[@]}"; do
    podman kube down "$OUT/runs/$id/play.yaml" >/dev/null 2>&1
    podman volume rm -f "ecoflight-sweep-$id" >/dev/null 2>&1
  done
  podman network rm -f "$NET" >/dev/null 2>&1
}
trap 'clog "interrupted"; kill $(jobs -p) 2>/dev/null; wait; cleanup; exit 130' INT TERM

podman network create "$NET" >/dev/null || { clog "cannot create network $NET"; exit 2; }
clog "${#MISSIONS[@]} missions (payload ${MASSES} kg x gust seeds ${SEEDS}), $PARALLEL at once, on network $NET; output $OUT"
LOAD0=$(cut -d' ' -f1-3 /proc/loadavg)
T0=$(now_s)
failed=0
for id in "${MISSIONS[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$PARALLEL" ]; do
    wait -n || failed=$((failed + 1))
  done
  run_one "$id" &
done
while [ "$(jobs -rp | wc -l)" -gt 0 ]; do wait -n || failed=$((failed + 1)); done
T1=$(now_s)
cleanup
WALL=$(elapsed "$T0" "$T1")
{
  echo "${#MISSIONS[@]} missions: payload ${MASSES} kg x gust seeds ${SEEDS} (plant.wind: one_cosine, 2 m/s peak, random amplitude, from 10 s every 15 s, 4 s long, direction x = y${GUST[*]:+; overrides: ${GUST[*]}})."
  echo "Parallel pods: $PARALLEL; sweep wall time $WALL s on $(nproc) cores ($(date -u +%Y-%m-%dT%H:%MZ), load average at the start: $LOAD0, at the end: $(cut -d" " -f1-3 /proc/loadavg))."
} > "$OUT/summary.txt"
/usr/bin/python3 "$K8S_DIR/sweep.py" aggregate "$OUT" >/dev/null || clog "aggregation failed"
clog "sweep done in $WALL s ($PARALLEL at once); $OUT/sweep.md, $OUT/sweep.csv, $OUT/sweep.png"
cat "$OUT/sweep.md" >&2
[ $failed -eq 0 ] || { clog "$failed missions left no report"; exit 1; }
exit 0
