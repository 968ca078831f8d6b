#!/usr/bin/env bash
# base-image.sh: makes the base image localhost/debian:12 without a registry (none is reachable
# here, so "FROM debian:12" cannot pull). debootstrap writes a minbase Debian 12 (bookworm) rootfs
# once into the cache ($ECOFLIGHT_CACHE_DIR/debian12-rootfs, default /var/cache/ecoflight, outside
# the checkout); `podman import` turns it into the image. Later runs reuse the cached rootfs, and
# do nothing at all when the image exists already.
#
# usage: base-image.sh [--force]   (--force: re-import the image from the cached rootfs)
#        ECOFLIGHT_CACHE_DIR=DIR   cache directory; rm -rf DIR/debian12-rootfs for a fresh debootstrap
#        ECOFLIGHT_DEBIAN_MIRROR=URL   mirror (default: the host's apt mirror)
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"
ECOFLIGHT_LOG_TAG=base-image
require_podman
FORCE=0
[ "${1:-}" = "--force" ] && FORCE=1

if [ $FORCE -eq 0 ] && podman image exists "$ECOFLIGHT_BASE_IMAGE"; then
  clog "$ECOFLIGHT_BASE_IMAGE exists"
  exit 0
fi

# The host's Debian mirror (deb822 or one-line sources), else deb.debian.org.
host_mirror() {
  local m
  m=$(grep -hs '^URIs:' /etc/apt/sources.list.d/*.sources | awk '{print $2}' | grep -v -- '-security' | head -1 || true)
  [ -n "$m" ] || m=$(grep -hs '^deb ' /etc/apt/sources.list | awk '{print $2}' | grep -v -- '-security' | head -1 || true)
  echo "${m:-http://deb.debian.org/debian}"
}
MIRROR=${ECOFLIGHT_DEBIAN_MIRROR:-$(host_mirror)}
SECURITY_MIRROR=${MIRROR%/debian}/debian-security

ROOTFS=$ECOFLIGHT_CACHE_DIR/debian12-rootfs
if [ ! -f "$ROOTFS/.ecoflight-complete" ]; then
  command -v debootstrap >/dev/null 2>&1 || die "debootstrap is not installed (apt-get install debootstrap)" 3
  mkdir -p "$ECOFLIGHT_CACHE_DIR"
  tmp=$ROOTFS.partial
  rm -rf "$tmp"
  clog "debootstrap --variant=minbase bookworm $tmp $MIRROR"
  t0=$(now_s)
  debootstrap --variant=minbase bookworm "$tmp" "$MIRROR" > "$ECOFLIGHT_CACHE_DIR/debootstrap.log" 2>&1 ||
    { tail -20 "$ECOFLIGHT_CACHE_DIR/debootstrap.log" >&2; die "debootstrap failed (log: $ECOFLIGHT_CACHE_DIR/debootstrap.log)"; }
  # The image's apt sees the same suites as a Debian 12 host: bookworm, -updates and -security,
  # so packages installed in a build match the versions the host's binaries were built against.
  rm -f "$tmp/etc/apt/sources.list"
  cat > "$tmp/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: $MIRROR
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: $SECURITY_MIRROR
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  # Smaller layers: no apt lists or package cache in the base.
  rm -rf "$tmp"/var/lib/apt/lists/* "$tmp"/var/cache/apt/archives/*.deb
  touch "$tmp/.ecoflight-complete"
  rm -rf "$ROOTFS"
  mv "$tmp" "$ROOTFS"
  clog "rootfs cached in $ROOTFS ($(du -sh "$ROOTFS" | cut -f1), $(elapsed "$t0" "$(now_s)") s)"
else
  clog "reusing the cached rootfs $ROOTFS"
fi

t0=$(now_s)
tar -C "$ROOTFS" --exclude=./.ecoflight-complete --exclude='./proc/*' --exclude='./sys/*' --exclude='./dev/*' -c . |
  podman import --change 'CMD ["/bin/bash"]' --change 'ENV LANG=C.UTF-8' - "$ECOFLIGHT_BASE_IMAGE" >/dev/null
clog "imported $ECOFLIGHT_BASE_IMAGE in $(elapsed "$t0" "$(now_s)") s"
