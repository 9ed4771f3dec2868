#!/usr/bin/python3
"""python-can (slcan) and canmatrix (config/walker.dbc) as the daemon side of walkersim's wheel
bus: commands encoded by canmatrix drive the simulated drives; their feedback, status and fault
frames (walkerd's encoder) are decoded by canmatrix. Usage: python_can_drives.py TTY DBC.
Exit 77 when python-can or canmatrix is missing."""

import sys
import time
import warnings

try:
    warnings.simplefilter("ignore")
    import can
    import canmatrix.formats
except ImportError as e:
    print(f"SKIPPED: {e} (tools/install-deps.sh installs python3-can and python3-canmatrix)")
    sys.exit(77)


def main():
    tty, dbc = sys.argv[1], sys.argv[2]
    db = canmatrix.formats.loadp_flat(dbc)
    by_id = {f.arbitration_id.id: f for f in db.frames}
    command, heartbeat = db.frame_by_name("WheelCommand"), db.frame_by_name("Heartbeat")
    raw = lambda frame, phys: {s.name: s.phys2raw(phys[s.name]) for s in frame.signals}
    bus = can.interface.Bus(interface="slcan", channel=tty, bitrate=500000, sleep_after_open=0)
    seen = {"DriveFeedback": [], "DriveStatus": [], "DriveFault": []}
    undecodable = 0

    def drain():
        # recv() returns None for each adapter reply line ("z" acks) as well as for "nothing
        # there", so poll a bounded number of times rather than stopping at the first None.
        nonlocal undecodable
        for _ in range(64):
            m = bus.recv(timeout=0)
            if m is None:
                continue
            frame = by_id.get(m.arbitration_id)
            if frame is None or len(m.data) != frame.size:
                undecodable += 1
                continue
            d = frame.decode(bytes(m.data))
            seen[frame.name].append({k: float(v.phys_value) for k, v in d.items()})

    # 2 s at 100 Hz: +5 N on wheels 2 and 4 (body x), drives enabled.
    t0 = time.monotonic()
    for k in range(200):
        bus.send(can.Message(arbitration_id=command.arbitration_id.id, is_extended_id=False,
                             data=command.encode(raw(command, {"Force1": 0, "Force2": 5,
                                                               "Force3": 0, "Force4": 5}))))
        bus.send(can.Message(arbitration_id=heartbeat.arbitration_id.id, is_extended_id=False,
                             data=heartbeat.encode(raw(heartbeat, {"Counter": k % 256, "Mode": 1,
                                                                   "Enable": 1}))))
        drain()
        time.sleep(max(0.0, t0 + 0.01 * (k + 1) - time.monotonic()))
    enabled = seen["DriveStatus"][-1]["State"] if seen["DriveStatus"] else None
    speed2 = seen["DriveFeedback"][-1]["WheelSpeed2"] if seen["DriveFeedback"] else 0.0
    # Then silence: the drives' watchdog must stop them and say why.
    t1 = time.monotonic()
    while time.monotonic() - t1 < 0.5:
        drain()
        time.sleep(0.01)
    bus.shutdown()

    counters = [int(s["Counter"]) for s in seen["DriveStatus"]]
    consecutive = all((b - a) % 256 == 1 for a, b in zip(counters, counters[1:]))
    faults = seen["DriveFault"]
    checks = {
        "feedback frames >= 150": len(seen["DriveFeedback"]) >= 150,
        "status counters consecutive": consecutive and len(counters) >= 15,
        "drives ENABLED while commanded": enabled == 1,
        "wheel 2 rolls forward under +5 N (WheelSpeed2 > 0.05 m/s)": speed2 > 0.05,
        "4 DriveFault frames with CommandTimeout after the silence":
            len(faults) == 4 and all(f["CommandTimeout"] == 1 for f in faults)
            and sorted(f["FaultWheel"] for f in faults) == [1, 2, 3, 4],
        "status FAULT after the silence": seen["DriveStatus"][-1]["State"] == 2,
        "every frame decodable by the DBC": undecodable == 0,
    }
    for what, ok in checks.items():
        print(("ok   " if ok else "FAIL ") + what)
    print(f"python-can + canmatrix: {len(seen['DriveFeedback'])} feedback, {len(counters)} status,"
          f" {len(faults)} fault frames; WheelSpeed2 {speed2:.3f} m/s")
    return 0 if all(checks.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
