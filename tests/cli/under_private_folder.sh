#!/usr/bin/env bash
# Issue 24: the suite's privilege-dropping tests, run once with the checkout and the build tree
# under a folder only its owner may enter — as a clone under /root, a Debian 12 home (0700) or
# `mktemp -d` is. The tests' children that become another user (uid 65534) must find what they
# exec and read in places that user can reach, never in the build tree.
#
#   under_private_folder.sh SRC BUILD
#
# How: in a private mount namespace (unshare, util-linux), the folder above SRC and BUILD is
# covered by an empty tmpfs of mode 0700, root's, and the tree itself is bound back at the same
# path through it — every path stays what the binaries have compiled in, and uid 65534 can no
# longer pass. Checked first: nobody cannot reach BUILD/bin/walkerctl there. Then each test
# program's privilege-dropping tests, which must pass and not skip (but for a skip a sanitizer
# build makes on purpose). Skipped (77) without root or without the means (unshare, setpriv, a
# mount namespace).
set -euo pipefail

src=$(realpath "$1")
build=$(realpath "$2")
skip() { echo "SKIPPED: $*"; exit 77; }
fail() { echo "under_private_folder: FAIL: $*" >&2; exit 1; }

if [[ ${WALKER_IN_PRIVATE_NAMESPACE:-} != 1 ]]; then
  [[ $(id -u) -eq 0 ]] || skip "needs root: a mount namespace, and tests that drop to uid 65534"
  for tool in unshare setpriv mount; do
    command -v "$tool" >/dev/null || skip "$tool not installed (Debian package util-linux/mount)"
  done
  # The tree both live in: the longest common folder of SRC and BUILD.
  top=$src
  while [[ $build != "$top" && $build != "$top"/* ]]; do top=$(dirname "$top"); done
  [[ $top != / && $(dirname "$top") != / ]] ||
    skip "$top: no folder between it and / to close (the check covers the folder above it)"
  unshare --mount --propagation private true 2>/dev/null || skip "no mount namespace here"
  exec env WALKER_IN_PRIVATE_NAMESPACE=1 WALKER_PRIVATE_TOP="$top" \
    unshare --mount --propagation private "$0" "$@"
fi

# In the private namespace: keep the tree at a staging point outside the folder to be covered,
# cover that folder with an empty 0700 tmpfs, and bind the tree back at its own path.
top=$WALKER_PRIVATE_TOP
above=$(dirname "$top")
stage_base=/run
[[ $above == /run || $above == /run/* ]] && stage_base=/dev/shm
stage=$(mktemp -d "$stage_base/walker-private-XXXXXX")
# The staging folder is the host's (only the mounts are private): gone when this ends.
trap 'umount "$stage" 2>/dev/null; rmdir "$stage" 2>/dev/null' EXIT
mount --bind "$top" "$stage"
mount -t tmpfs -o mode=0700,uid=0,gid=0,size=1m walker-private "$above"
mkdir -p "$top"
mount --bind "$stage" "$top"
echo "private: $above is an empty root-only 0700 folder here; $top bound through it"
# A clone in /tmp itself: the tests' temporary folders go where others can still reach them.
if [[ $above == /tmp ]]; then
  export TMPDIR=/dev/shm TEST_TMPDIR=/dev/shm
  echo "private: /tmp is covered too: TMPDIR=/dev/shm"
fi

if setpriv --reuid=65534 --regid=65534 --clear-groups test -x "$build/bin/walkerctl" 2>/dev/null; then
  fail "uid 65534 still reaches $build/bin/walkerctl: the folder above is not closed"
fi
echo "private: uid 65534 cannot reach $build/bin/walkerctl"

# gtest programs and the filters of their tests that fork a child as another user.
checks=(
  "test_control_server PeerCredentialTest.*"
  "test_pseudo_terminal PseudoTerminal.SetAccessToAGroupNotOursNamesTheCall:PseudoTerminal.AKilledClientsExclusiveFlagIsClearedOnceItIsGone"
  "test_serial_port SerialPort.PermissionDeniedNamesThePathAndTheGroup"
  "test_metrics_exporter MetricsExporter.AFolderItMayNotWriteIsAFailureNamingIt"
  "test_realtime Realtime.WithoutPrivilegesEachStepDegradesWithExactlyOneWarning"
)
failed=0
for check in "${checks[@]}"; do
  read -r program filter <<<"$check"
  log=$(mktemp)
  if ! "$build/bin/$program" --gtest_filter="$filter" >"$log" 2>&1; then
    cat "$log"
    echo "under_private_folder: FAIL: $program --gtest_filter=$filter" >&2
    failed=1
  elif grep -q '^\[  SKIPPED \]' "$log" && ! grep -qi 'sanitizer' "$log"; then
    grep -A1 'Skipped$' "$log" || true
    echo "under_private_folder: FAIL: $program skipped a test here (it must run)" >&2
    failed=1
  else
    echo "ok: $program ($(grep -c '^\[       OK \]' "$log") tests)"
  fi
  rm -f "$log"
done

# walkerd as user nobody against walkersim's ptys (tests/cli/walkerd_unit_checks.py).
work=$(mktemp -d)
if out=$(/usr/bin/python3 "$src/tests/cli/walkerd_unit_checks.py" nonroot "$build/bin" \
  "$src/config/walkerd.toml" "$work" 2>&1); then
  echo "ok: walkerd_unit_checks nonroot"
else  # a skip (exit 77) fails here too: it must run
  echo "$out"
  echo "under_private_folder: FAIL: walkerd_unit_checks nonroot" >&2
  failed=1
fi
rm -rf "$work"
[[ $failed -eq 0 ]] || exit 1
echo "under_private_folder: every privilege-dropping test passed with the tree closed to others"
