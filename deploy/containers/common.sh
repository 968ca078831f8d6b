# Shared settings of the container scripts (sourced, not run). docs/deployment.md, "Containers".
#
# Every podman call of these scripts runs with CONTAINERS_CONF pointing at containers.conf beside
# this file (fixed ulimits: podman's default "host" ulimits fail here with "error setting rlimit
# type 7"; runc; netavark, whose aardvark-dns resolves container names on a bridge network).

ECOFLIGHT_CONTAINERS_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ECOFLIGHT_ROOT=$(cd "$ECOFLIGHT_CONTAINERS_DIR/../.." && pwd)
export CONTAINERS_CONF=${CONTAINERS_CONF:-$ECOFLIGHT_CONTAINERS_DIR/containers.conf}
# The debootstrap rootfs of the base image is cached here (outside the checkout) for later runs.
# Default /var/cache/ecoflight, or ~/.cache/ecoflight for a user who cannot write /var/cache.
if [ -z "${ECOFLIGHT_CACHE_DIR:-}" ]; then
  if [ -w /var/cache ] || [ -w /var/cache/ecoflight ]; then ECOFLIGHT_CACHE_DIR=/var/cache/ecoflight
  else ECOFLIGHT_CACHE_DIR=${XDG_CACHE_HOME:-$HOME/.cache}/ecoflight; fi
fi
ECOFLIGHT_BASE_IMAGE=${ECOFLIGHT_BASE_IMAGE:-localhost/debian:12}
ECOFLIGHT_IMAGE=${ECOFLIGHT_IMAGE:-localhost/ecoflight:latest}

clog() { echo "[${ECOFLIGHT_LOG_TAG:-containers}] $*" >&2; }
die() { clog "error: $*"; exit "${2:-1}"; }

# Seconds since the epoch with milliseconds, and a duration between two of them.
now_s() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }

require_podman() {
  command -v podman >/dev/null 2>&1 || die "podman is not installed (apt-get install podman runc netavark aardvark-dns catatonit debootstrap)" 3
}
