#!/usr/bin/env bash
# Installs those of the named Debian packages that are not installed yet, in one apt-get run (with
# sudo when not root). Used by scripts/setup.sh, scripts/setup-web.sh and .ci/run.
#   scripts/apt-install.sh WHAT_FOR PACKAGE...
set -euo pipefail
what=$1
shift
missing=()
for p in "$@"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "ecoflight: installing ${#missing[@]} missing Debian packages ($what): ${missing[*]}" >&2
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
