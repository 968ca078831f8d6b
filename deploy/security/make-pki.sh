#!/usr/bin/env bash
# make-pki.sh: the DDS-Security credentials of one ecoflight deployment, with openssl only
# (docs/security.md).
#
#   deploy/security/make-pki.sh [OUTDIR]      # default: build/security (never committed)
#
# Makes, in OUTDIR:
#   ca/identity_ca.{pem,key.pem}       the identity CA: signs each participant's certificate
#   ca/permissions_ca.{pem,key.pem}    the permissions CA: signs governance and permissions
#   <identity>/                        one directory per identity, everything that participant needs:
#     identity_ca.pem permissions_ca.pem governance.p7s permissions.p7s cert.pem key.pem
# for the identities plant energy_monitor cruise_regulator trajectory_optimizer mission recorder
# status plan-client intruder (the last one: valid, but permitted only to read heartbeats; for the
# negative tests). The CA keys stay in OUTDIR/ca: only <identity>/ is mounted into a service.
# Keys are ECDSA P-256, signatures SHA-256 (what Fast DDS' builtin.PKI-DH and
# builtin.Access-Permissions accept). Existing CAs in OUTDIR are reused, so re-running the script
# renews every identity certificate and re-signs the documents (rotation, docs/security.md);
# delete OUTDIR to start a new trust domain.
#
# Environment: ECOFLIGHT_PKI_DAYS (validity of the identity certificates and the permission
# grants, default 365), ECOFLIGHT_PKI_CA_DAYS (of the CAs, default 3650).
# Exit code: 0 done, 2 bad usage, 1 an openssl step failed (its output is printed).
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
case "${1:-}" in
  -h|--help) sed -n '2,22p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
esac
[ $# -le 1 ] || { echo "usage: make-pki.sh [OUTDIR]" >&2; exit 2; }
OUT=${1:-$ROOT/build/security}
DAYS=${ECOFLIGHT_PKI_DAYS:-365}
CA_DAYS=${ECOFLIGHT_PKI_CA_DAYS:-3650}
[[ "$DAYS" =~ ^[1-9][0-9]*$ ]] || { echo "make-pki.sh: ECOFLIGHT_PKI_DAYS='$DAYS' is not a positive integer" >&2; exit 2; }
[[ "$CA_DAYS" =~ ^[1-9][0-9]*$ ]] || { echo "make-pki.sh: ECOFLIGHT_PKI_CA_DAYS='$CA_DAYS' is not a positive integer" >&2; exit 2; }
command -v openssl > /dev/null || { echo "make-pki.sh: openssl is not installed" >&2; exit 1; }
IDENTITIES=(plant energy_monitor cruise_regulator trajectory_optimizer mission recorder status plan-client intruder)

umask 077  # keys are readable by their owner only
mkdir -p "$OUT/ca"
OUT=$(cd "$OUT" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

run() {  # run openssl quietly; on failure show what it said
  if ! openssl "$@" > "$tmp/ssl.log" 2>&1; then
    echo "make-pki.sh: openssl $1 failed:" >&2
    cat "$tmp/ssl.log" >&2
    exit 1
  fi
}

# A self-signed CA (kept when it exists: rotation re-issues only what it signs).
make_ca() {  # make_ca NAME CN KEY_USAGE
  local name=$1 cn=$2 usage=$3
  [ -s "$OUT/ca/$name.pem" ] && [ -s "$OUT/ca/$name.key.pem" ] && return
  run ecparam -name prime256v1 -genkey -noout -out "$OUT/ca/$name.key.pem"
  run req -new -x509 -sha256 -days "$CA_DAYS" -key "$OUT/ca/$name.key.pem" -out "$OUT/ca/$name.pem" \
    -subj "/O=ecoflight/CN=$cn" -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,$usage"
}
make_ca identity_ca "ecoflight identity CA" keyCertSign,cRLSign
# S/MIME verification (openssl's and Fast DDS' PKCS7_verify) wants a signer that may sign data.
make_ca permissions_ca "ecoflight permissions CA" keyCertSign,cRLSign,digitalSignature

# The grants' validity is the certificates': from now for DAYS days (UTC, the format of the XSD).
not_before=$(date -u +%Y-%m-%dT%H:%M:%S)
not_after=$(date -u -d "+$DAYS days" +%Y-%m-%dT%H:%M:%S)
sed -e "s/@NOT_BEFORE@/$not_before/g" -e "s/@NOT_AFTER@/$not_after/g" "$HERE/permissions.xml" > "$tmp/permissions.xml"
sign() {  # sign IN OUT: S/MIME, clear text, by the permissions CA (what Access-Permissions verifies)
  run smime -sign -text -in "$1" -out "$2" -signer "$OUT/ca/permissions_ca.pem" -inkey "$OUT/ca/permissions_ca.key.pem"
}
sign "$HERE/governance.xml" "$tmp/governance.p7s"
sign "$tmp/permissions.xml" "$tmp/permissions.p7s"

for id in "${IDENTITIES[@]}"; do
  grep -q "<subject_name>CN=$id,O=ecoflight</subject_name>" "$HERE/permissions.xml" ||
    { echo "make-pki.sh: $HERE/permissions.xml has no grant for CN=$id,O=ecoflight" >&2; exit 1; }
  d=$OUT/$id
  mkdir -p "$d"
  run ecparam -name prime256v1 -genkey -noout -out "$tmp/key.pem"
  run req -new -sha256 -key "$tmp/key.pem" -out "$tmp/req.csr" -subj "/O=ecoflight/CN=$id"
  printf 'basicConstraints=CA:FALSE\nkeyUsage=critical,digitalSignature,keyAgreement\n' > "$tmp/ext.cnf"
  run x509 -req -sha256 -days "$DAYS" -in "$tmp/req.csr" -CA "$OUT/ca/identity_ca.pem" -CAkey "$OUT/ca/identity_ca.key.pem" \
    -set_serial "0x$(openssl rand -hex 16)" -extfile "$tmp/ext.cnf" -out "$tmp/cert.pem"
  # Replace the files of a directory together (a running service keeps the old ones it has read).
  cp "$tmp/key.pem" "$d/key.pem"
  cp "$tmp/cert.pem" "$d/cert.pem"
  cp "$OUT/ca/identity_ca.pem" "$d/identity_ca.pem"
  cp "$OUT/ca/permissions_ca.pem" "$d/permissions_ca.pem"
  cp "$tmp/governance.p7s" "$d/governance.p7s"
  cp "$tmp/permissions.p7s" "$d/permissions.p7s"
  chmod 600 "$d/key.pem"
  chmod 644 "$d/cert.pem" "$d/identity_ca.pem" "$d/permissions_ca.pem" "$d/governance.p7s" "$d/permissions.p7s"
done
echo "make-pki.sh: ${#IDENTITIES[@]} identities in $OUT (valid until $not_after UTC); CA keys in $OUT/ca"
