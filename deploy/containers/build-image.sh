#!/usr/bin/env bash
# build-image.sh: builds the ecoflight image (docs/deployment.md, "Containers").
#
#   build-image.sh                     multi-stage build from source (Containerfile target "runtime")
#   build-image.sh --prebuilt [DIR]    runtime image from the binaries of an existing build directory
#                                      (default: $ECOFLIGHT_BUILD_DIR or build/; target "runtime-prebuilt")
# Options: -t IMAGE (default localhost/ecoflight:latest), --no-cache (rebuild every layer),
#   --ref REF: the source (and deploy/config) of a git commit instead of the working tree
#   (e.g. --ref HEAD: what is committed, without uncommitted edits).
# Makes the base image first when it is missing (base-image.sh; its rootfs is cached outside the
# checkout). Prints the build's wall time and the image's size at the end.
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"
ECOFLIGHT_LOG_TAG=build-image
require_podman

MODE=source
PREBUILT_DIR=${ECOFLIGHT_BUILD_DIR:-$ECOFLIGHT_ROOT/build}
IMAGE=$ECOFLIGHT_IMAGE
EXTRA=()
REF=""
while [ $# -gt 0 ]; do
  case "$1" in
    --prebuilt) MODE=prebuilt
                if [ $# -gt 1 ] && [ "${2#-}" = "$2" ]; then PREBUILT_DIR=$2; shift; fi
                shift ;;
    -t|--tag) IMAGE=$2; shift 2 ;;
    --no-cache) EXTRA+=(--no-cache); shift ;;
    --ref) REF=$2; shift 2 ;;
    -h|--help) sed -n '2,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown argument '$1' (see --help)" 2 ;;
  esac
done

t_start=$(now_s)
"$ECOFLIGHT_CONTAINERS_DIR/base-image.sh"

# The build context: only what the target needs (never the build tree or .git).
CTX=$(mktemp -d "${TMPDIR:-/tmp}/ecoflight-image.XXXXXX")
trap 'rm -rf "$CTX"' EXIT
mkdir -p "$CTX/src" "$CTX/prebuilt/bin" "$CTX/image"
if [ -n "$REF" ]; then
  git -C "$ECOFLIGHT_ROOT" rev-parse --verify -q "$REF^{commit}" >/dev/null || die "--ref $REF is not a commit" 2
  mkdir -p "$CTX/image/config"
  git -C "$ECOFLIGHT_ROOT" archive "$REF" deploy/config | tar -C "$CTX/image/config" --strip-components=2 -x
else
  cp -r "$ECOFLIGHT_ROOT/deploy/config" "$CTX/image/config"
fi
cp "$ECOFLIGHT_CONTAINERS_DIR/fastdds-udp.xml" "$CTX/image/"
# The dashboard of ecoflight-foxglove-bridge: the page, and uPlot's two files when installed.
WEB=$ECOFLIGHT_ROOT/services/foxglove_bridge/web
mkdir -p "$CTX/image/web"
cp "$WEB"/index.html "$WEB"/dashboard.js "$WEB"/dashboard.css "$CTX/image/web/"
if [ -d "$WEB/node_modules/uplot/dist" ]; then
  mkdir -p "$CTX/image/web/node_modules/uplot/dist"
  cp "$WEB"/node_modules/uplot/dist/uPlot.iife.min.js "$WEB"/node_modules/uplot/dist/uPlot.min.css "$CTX/image/web/node_modules/uplot/dist/"
fi
for s in ecoflight-discovery-server ecoflight-sidecar ecoflight-check-image; do
  install -m 755 "$ECOFLIGHT_CONTAINERS_DIR/$s" "$CTX/image/$s"
done
if [ "$MODE" = source ]; then
  TARGET=runtime
  if [ -n "$REF" ]; then
    git -C "$ECOFLIGHT_ROOT" archive "$REF" | tar -C "$CTX/src" -x
  # The working tree as git sees it: tracked and untracked-but-not-ignored files.
  elif git -C "$ECOFLIGHT_ROOT" rev-parse --git-dir >/dev/null 2>&1; then
    (cd "$ECOFLIGHT_ROOT" &&
       git ls-files -z --cached --others --exclude-standard |
       while IFS= read -r -d '' f; do [ -e "$f" ] && printf '%s\0' "$f"; done |
       tar --null -T - -c) | tar -C "$CTX/src" -x
  else
    tar -C "$ECOFLIGHT_ROOT" --exclude='./build*' --exclude=./.git -c . | tar -C "$CTX/src" -x
  fi
else
  TARGET=runtime-prebuilt
  S=$PREBUILT_DIR/services
  for b in plant/ecoflight-plant energy_monitor/ecoflight-energy-monitor cruise_regulator/ecoflight-cruise-regulator \
           trajectory_optimizer/ecoflight-trajectory-optimizer trajectory_optimizer/ecoflight-plan \
           trajectory_optimizer/ecoflight-plan-client mission/ecoflight-mission recorder/ecoflight-recorder \
           tools/ecoflight-status tools/ecoflight-topics tools/ecoflight-echo foxglove_bridge/ecoflight-foxglove-bridge \
           ecoflight-config ecoflight-epm; do
    [ -x "$S/$b" ] || die "$S/$b is missing: build first (scripts/setup.sh), or pass the build directory" 2
    cp "$S/$b" "$CTX/prebuilt/bin/"
  done
  strip "$CTX"/prebuilt/bin/ecoflight-* 2>/dev/null || true
  dsrv=$(command -v fast-discovery-server || true)
  [ -n "$dsrv" ] || die "fast-discovery-server is missing (apt-get install fastdds-tools)" 2
  cp "$dsrv" "$CTX/prebuilt/bin/"
fi

clog "podman build --target $TARGET -t $IMAGE (context $(du -sh "$CTX" | cut -f1))"
previous=$(podman image inspect "$IMAGE" --format '{{.Id}}' 2>/dev/null || true)
t0=$(now_s)
podman build "${EXTRA[@]}" --target "$TARGET" --build-arg BASE_IMAGE="$ECOFLIGHT_BASE_IMAGE" \
  -f "$ECOFLIGHT_CONTAINERS_DIR/Containerfile" -t "$IMAGE" "$CTX"
t1=$(now_s)
size=$(podman image inspect "$IMAGE" --format '{{.Size}}')
# The image this tag named before, now untagged: remove it (no pile of 190 MB leftovers). The
# source build's build stage stays as the layer cache of the next build.
if [ -n "$previous" ] && [ "$previous" != "$(podman image inspect "$IMAGE" --format '{{.Id}}')" ] &&
   [ -z "$(podman image inspect "$previous" --format '{{join .RepoTags ","}}' 2>/dev/null)" ]; then
  podman rmi "$previous" >/dev/null 2>&1 || true
fi
clog "built $IMAGE ($TARGET) in $(elapsed "$t0" "$t1") s (with the base image: $(elapsed "$t_start" "$t1") s);" \
     "size $(awk -v s="$size" 'BEGIN { printf "%.0f MB", s / 1e6 }')"
