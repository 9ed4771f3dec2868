#!/usr/bin/python3
"""config/walker.dbc read by canmatrix (Debian python3-canmatrix, a DBC reader nobody here
wrote) against walkerd's codec (through `walkerctl can-frame`): for random physical values of
every signal of every message, canmatrix's bytes equal ours, and each side decodes the other's
bytes to the same physical values. Usage: canmatrix_dbc.py WALKERCTL DBC. Exit 77 (skipped)
when canmatrix is not installed."""

import random
import subprocess
import sys
import warnings

try:
    warnings.simplefilter("ignore")
    import canmatrix.formats
except ImportError:
    print("SKIPPED: python3-canmatrix is not installed (tools/install-deps.sh installs it)")
    sys.exit(77)

# walkerctl's encode arguments per message, in the order it takes them.
ARGS = {
    "WheelCommand": ["Force1", "Force2", "Force3", "Force4"],
    "DriveFeedback": ["WheelSpeed1", "WheelSpeed2", "WheelSpeed3", "WheelSpeed4"],
    "Heartbeat": ["Counter", "Mode", "Enable"],
    "DriveStatus": ["Counter", "State", "faults", "FaultWheels"],
    "DriveFault": ["FaultWheel", "faults"],
}
FAULT_BITS = ["Overcurrent", "Overtemperature", "EncoderFault", "Undervoltage", "CommandTimeout"]


def random_raw(frame, rng):
    """Raw values for every signal, within the DBC's [min|max] range."""
    raw = {}
    for s in frame.signals:
        lo, hi = s.phys2raw(s.min), s.phys2raw(s.max)
        raw[s.name] = rng.randint(int(lo), int(hi))
    return raw


def walkerctl_args(name, frame, raw):
    phys = {s.name: float(s.raw2phys(raw[s.name])) for s in frame.signals}
    faults = sum((1 << i) for i, b in enumerate(FAULT_BITS) if phys.get(b, 0) == 1)
    values = []
    for a in ARGS[name]:
        values.append(faults if a == "faults" else phys[a])
    return name + " " + " ".join(repr(v) for v in values), phys


def main():
    walkerctl, dbc = sys.argv[1], sys.argv[2]
    db = canmatrix.formats.loadp_flat(dbc)
    rng = random.Random(6)
    lines, expected = [], []
    for name in ARGS:
        frame = db.frame_by_name(name)
        assert frame is not None, f"{name} missing from {dbc}"
        for _ in range(300):
            raw = random_raw(frame, rng)
            line, phys = walkerctl_args(name, frame, raw)
            lines.append(line)
            expected.append((frame, bytes(frame.encode(raw)), phys))
    ours = subprocess.run([walkerctl, "can-frame", "encode"], input="\n".join(lines),
                          capture_output=True, text=True, check=True).stdout.split()
    assert len(ours) == len(expected), (len(ours), len(expected))
    mismatches = 0
    for (frame, cm_bytes, phys), text in zip(expected, ours):
        ident, data = text.split("#")
        ours_bytes = bytes.fromhex(data)
        ok = int(ident, 16) == frame.arbitration_id.id and ours_bytes == cm_bytes
        decoded = frame.decode(ours_bytes)  # canmatrix decodes our bytes
        for sig, value in phys.items():
            ok = ok and abs(float(decoded[sig].phys_value) - value) < 1e-9
        if not ok:
            mismatches += 1
            if mismatches <= 5:
                print(f"mismatch {frame.name}: ours {text} canmatrix {cm_bytes.hex()} values {phys}")
    # ... and our decoder reads canmatrix's bytes to canmatrix's physical values.
    frames = [f"{frame.arbitration_id.id:03X}#{b.hex().upper()}" for frame, b, _ in expected]
    import json
    decoded = [json.loads(l) for l in subprocess.run(
        [walkerctl, "can-frame", "decode"], input="\n".join(frames), capture_output=True,
        text=True, check=True).stdout.splitlines()]
    for (frame, _, phys), ours in zip(expected, decoded):
        if ours.get("name") != frame.name or any(abs(ours[k] - v) > 1e-9 for k, v in phys.items()):
            mismatches += 1
            if mismatches <= 10:
                print(f"decode mismatch {frame.name}: ours {ours} canmatrix {phys}")
    print(f"canmatrix {canmatrix.__version__ if hasattr(canmatrix, '__version__') else ''}: "
          f"{len(expected)} frames of {len(ARGS)} messages, {mismatches} mismatches")
    return 0 if mismatches == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
