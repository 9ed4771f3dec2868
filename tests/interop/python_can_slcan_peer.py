#!/usr/bin/python3
"""python-can's slcan interface (Debian python3-can) as the far end of walkerd's SLCAN transport
over a pseudo-terminal pair: sends COUNT frames of the shared sequence (seed 1), then receives
COUNT frames and checks each against the sequence (seed 2). Exit 0 when nothing was lost or
altered. Usage: python_can_slcan_peer.py TTY COUNT"""

import sys
import time

import can

from frame_sequence import frame, same


def main() -> int:
    tty, count = sys.argv[1], int(sys.argv[2])
    bus = can.interface.Bus(interface="slcan", channel=tty, bitrate=500000, sleep_after_open=0)
    t0 = time.monotonic()
    for i in range(count):
        bus.send(frame(i, 1))
    sent_s = time.monotonic() - t0
    bad = 0
    received = 0
    deadline = time.monotonic() + 120
    while received < count and time.monotonic() < deadline:
        m = bus.recv(timeout=1.0)
        if m is None:
            continue
        if not same(m, frame(received, 2)):
            bad += 1
            if bad <= 5:
                print(f"python-can: frame {received} altered: got {m}, want {frame(received, 2)}")
        received += 1
    bus.shutdown()
    print(f"python-can: sent {count} in {sent_s:.2f} s, received {received} of {count}, "
          f"{bad} altered, {time.monotonic() - t0:.2f} s in all")
    return 0 if received == count and bad == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
