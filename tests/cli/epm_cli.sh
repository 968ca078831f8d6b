#!/usr/bin/env bash
# End-to-end checks of the ecoflight-epm and ecoflight-config executables.
#   usage: epm_cli.sh BUILD_SERVICES_DIR
set -uo pipefail
bin=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# Exact header and the default grid 0.5..25 step 0.5 (50 rows).
"$bin/ecoflight-epm" > "$tmp/epm.csv" 2> "$tmp/err.txt" || fail "ecoflight-epm exited $?"
header='airspeed_mps,epm_root_Jpm,epm_hover_Jpm,epm_glauert_Jpm,range_root_m,thrust_N,alpha_rad,w_root_mps'
[ "$(head -1 "$tmp/epm.csv")" = "$header" ] || fail "header is '$(head -1 "$tmp/epm.csv")'"
[ "$(tail -n +2 "$tmp/epm.csv" | wc -l)" -eq 50 ] || fail "expected 50 rows"
[ "$(sed -n 2p "$tmp/epm.csv" | cut -d, -f1)" = "0.5" ] || fail "first airspeed"
[ "$(tail -1 "$tmp/epm.csv" | cut -d, -f1)" = "25" ] || fail "last airspeed"
grep -Eq '^optimum root +airspeed_mps=11\.9[0-9]* epm_Jpm=42\.49' "$tmp/err.txt" || fail "root optimum on stderr: $(cat "$tmp/err.txt")"

# Grid flags.
"$bin/ecoflight-epm" --from 10 --to 12 --step 1 --quiet > "$tmp/g.csv" || fail "grid run"
[ "$(tail -n +2 "$tmp/g.csv" | cut -d, -f1 | tr '\n' ' ')" = "10 11 12 " ] || fail "grid 10..12: $(cat "$tmp/g.csv")"

# Another drone from --config changes the curve (no payload: lighter, lower EPM).
printf 'version: 1\ndrone:\n  payload:\n    mass_kg: 0\n' > "$tmp/light.yaml"
light=$("$bin/ecoflight-epm" --config "$tmp/light.yaml" --from 12 --to 12 --quiet | tail -1 | cut -d, -f2)
paper=$("$bin/ecoflight-epm" --from 12 --to 12 --quiet | tail -1 | cut -d, -f2)
awk -v a="$light" -v b="$paper" 'BEGIN { exit !(a < b) }' || fail "lighter drone EPM $light not below $paper"

# A typo'd key: exit code 3 and a message naming the key.
printf 'version: 1\ndrone:\n  arm_lenght_m: 0.2\n' > "$tmp/typo.yaml"
"$bin/ecoflight-epm" --config "$tmp/typo.yaml" > /dev/null 2> "$tmp/typo.txt"
rc=$?
[ $rc -eq 3 ] || fail "typo exit code $rc"
grep -q "drone.arm_lenght_m" "$tmp/typo.txt" || fail "message does not name the key: $(cat "$tmp/typo.txt")"
"$bin/ecoflight-config" check "$tmp/typo.yaml" 2> /dev/null && fail "ecoflight-config check accepted a typo"

# Bad flags: exit code 2.
"$bin/ecoflight-epm" --step 0 > /dev/null 2>&1
[ $? -eq 2 ] || fail "--step 0 should be a usage error"
"$bin/ecoflight-epm" --from 5 --to 1 > /dev/null 2>&1
[ $? -eq 2 ] || fail "--to below --from should be a usage error"
echo "ok"
