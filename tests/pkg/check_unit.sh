#!/usr/bin/env bash
# check_unit.sh ROOT [MAX_EXPOSURE]: walkerd.service as installed under ROOT (a whole system: "/"
# on a walker, or the package test's scratch root) passes `systemd-analyze verify` without a
# single line of output, and its `systemd-analyze security --offline=yes` overall exposure is at
# most MAX_EXPOSURE (default 2.0). Prints the exposure and what it is made of.
# Neither needs systemd to be running: both read the unit files under ROOT. For the moment of the
# check it writes a broken copy of the unit into ROOT/usr/local/lib/systemd/system.
set -euo pipefail
root=${1:?usage: check_unit.sh ROOT [MAX_EXPOSURE]}
max=${2:-2.0}
unit=walkerd.service
fail() {
  echo "check_unit: FAIL: $*" >&2
  exit 1
}
command -v systemd-analyze >/dev/null ||
  { echo "SKIPPED: systemd-analyze not installed (Debian package systemd; tools/install-deps.sh)"; exit 77; }
[[ -f $root/lib/systemd/system/$unit ]] || fail "$root/lib/systemd/system/$unit: not installed"

# verify exits 0 on unknown keys and on values it ignores (it only warns), so the test is the
# output: any line fails. It also checks that ExecStart's and ExecReload's programs exist in ROOT.
verify() { systemd-analyze verify --root="$root" "$1" 2>&1; }
if ! out=$(verify "$unit") || [[ -n $out ]]; then
  fail "systemd-analyze verify $unit under $root is not clean:"$'\n'"$out"
fi
echo "check_unit: systemd-analyze verify $unit: clean (no output)"

# The check above must be able to fail: a copy with one unknown key has to be reported. With
# --root, verify finds units by name in ROOT's unit path only, so the canary goes (for the
# moment of this check) into ROOT/usr/local/lib/systemd/system.
canary=walkerd-canary-$$.service
local_units=$root/usr/local/lib/systemd/system
made= # the top-most folder this script creates, removed again with what is below it
if [[ ! -d $local_units ]]; then
  made=$local_units
  while [[ ! -d $(dirname "$made") ]]; do made=$(dirname "$made"); done
  mkdir -p "$local_units"
fi
cleanup() {
  rm -f "$local_units/$canary"
  local d=$local_units
  while [[ -n $made ]]; do
    rmdir "$d"
    [[ $d != "$made" ]] || break
    d=$(dirname "$d")
  done
}
trap cleanup EXIT
sed 's/^NoNewPrivileges=yes$/&\nHardening=maximum/' "$root/lib/systemd/system/$unit" \
  >"$local_units/$canary"
out=$(verify "$canary" || true)
[[ $out == *"Unknown key 'Hardening'"* ]] ||
  fail "systemd-analyze verify did not report an unknown key in a broken copy: '$out'"

report=$(systemd-analyze security --offline=yes --root="$root" "$unit" 2>&1) ||
  fail "systemd-analyze security failed:"$'\n'"$report"
exposure=$(sed -n "s/^.*Overall exposure level for $unit: \([0-9][0-9]*\.[0-9]\).*$/\1/p" <<<"$report")
[[ -n $exposure ]] || fail "no overall exposure level in:"$'\n'"$report"
# What the exposure is made of: the settings that do not score full marks.
grep '✗' <<<"$report" | sed 's/  */ /g' || true
echo "check_unit: overall exposure $exposure (at most $max)"
awk -v e="$exposure" -v m="$max" 'BEGIN { exit !(e <= m) }' ||
  fail "overall exposure $exposure is above $max"
