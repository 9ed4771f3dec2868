#!/usr/bin/env bash
# walkersim_hal_check.sh BIN CONFIG SECONDS CHECK [--set key=value ...]
#
# Starts walkersim (IMU and SLCAN pseudo-terminals linked into a temporary directory, UDP to a
# free loopback port), runs `walkerctl hal-check` (walkerd's loop held in IDLE) against it over
# those real devices for SECONDS, stops walkersim, and evaluates CHECK — a Python expression over
# `c` (hal-check's report) and `s` (walkersim's counters) — printing both reports.
# The --set options go to walkersim (fault injection).
set -euo pipefail
bin=$1 cfg=$2 seconds=$3 check=$4
shift 4
dir=$(mktemp -d)
sim_pid=
cleanup() {
  [[ -n $sim_pid ]] && kill "$sim_pid" 2>/dev/null || true
  rm -rf "$dir"
}
trap cleanup EXIT

port=$(/usr/bin/python3 -c 'import socket; s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
# Authenticated as on the walker: a key of this run's own, shared by the sender and the receiver.
"$bin/walkerctl" udp-key "$dir/udp.key" >/dev/null
udp=(--set "hal.udp.bind=\"127.0.0.1:$port\"" --set "hal.udp.hmac_key_file=\"$dir/udp.key\"")

"$bin/walkersim" --config "$cfg" --seconds $((seconds + 30)) --json "${udp[@]}" \
  --set "walkersim.imu_link=\"$dir/imu\"" --set "walkersim.can_link=\"$dir/can\"" "$@" \
  >"$dir/sim.out" 2>"$dir/sim.err" &
sim_pid=$!
for _ in $(seq 100); do
  grep -q '^walkersim: running' "$dir/sim.out" 2>/dev/null && break
  sleep 0.1
done
grep -q '^walkersim: running' "$dir/sim.out" || { cat "$dir/sim.out" "$dir/sim.err"; exit 1; }
head -4 "$dir/sim.out"

"$bin/walkerctl" hal-check --config "$cfg" --seconds "$seconds" --json \
  "${udp[@]}" --set "hal.imu.device=\"$dir/imu\"" --set 'hal.can.transport="slcan"' \
  --set "hal.can.device=\"$dir/can\"" >"$dir/check.json"
kill -TERM "$sim_pid"
wait "$sim_pid" || { echo "walkersim failed"; cat "$dir/sim.err"; exit 1; }
sim_pid=

/usr/bin/python3 - "$dir/check.json" "$dir/sim.out" "$check" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
text = open(sys.argv[2]).read()
s = json.loads(text[text.index("\n{") + 1:])
print("hal-check:", json.dumps(c, indent=1, sort_keys=True))
print("walkersim:", json.dumps(s, indent=1, sort_keys=True))
ok = eval(sys.argv[3], {}, {"c": c, "s": s})
print("check:", sys.argv[3], "->", ok)
sys.exit(0 if ok else 1)
PY
