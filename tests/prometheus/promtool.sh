#!/bin/sh
# promtool.sh check metrics FILE | check rules FILE | test rules FILE: Debian's promtool on
# walkerd's metrics and alert rules (docs/metrics.md). `check metrics` must be silent as well as
# succeed (a lint finding is a line). Exit 77 (skipped) without promtool.
command -v promtool >/dev/null ||
  { echo "SKIPPED: promtool not installed (Debian package prometheus; tools/install-deps.sh)"; exit 77; }
if [ "$1 $2" = "check metrics" ]; then
  out=$(promtool check metrics <"$3" 2>&1)
  rc=$?
  [ -n "$out" ] && printf '%s\n' "$out"
  [ $rc -eq 0 ] && [ -z "$out" ] && echo "promtool check metrics $3: clean"
  exit $((rc != 0 || ${#out} != 0))
fi
exec promtool "$@"
