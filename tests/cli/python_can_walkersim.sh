#!/usr/bin/env bash
# python_can_walkersim.sh WALKERSIM CONFIG DBC: walkersim's SLCAN pseudo-terminal driven by
# python-can with frames encoded and decoded by canmatrix (tests/interop/python_can_drives.py).
# Only the CAN side is looked at: walkersim's datagrams go unsigned to the discard port.
set -euo pipefail
sim=$1 cfg=$2 dbc=$3
here=$(cd "$(dirname "$0")/../interop" && pwd)
dir=$(mktemp -d)
sim_pid=
trap '[[ -n $sim_pid ]] && kill $sim_pid 2>/dev/null; rm -rf "$dir"' EXIT
"$sim" --config "$cfg" --seconds 60 --json --set "walkersim.can_link=\"$dir/can\"" \
  --set 'hal.udp.bind="127.0.0.1:9"' --set 'hal.udp.authentication="none"' >"$dir/sim.out" 2>&1 &
sim_pid=$!
for _ in $(seq 100); do [[ -e $dir/can ]] && break; sleep 0.1; done
set +e
/usr/bin/python3 "$here/python_can_drives.py" "$dir/can" "$dbc"
rc=$?
set -e
kill -TERM "$sim_pid"; wait "$sim_pid" || true; sim_pid=
grep -A12 '"can"' "$dir/sim.out" || cat "$dir/sim.out"
exit $rc
