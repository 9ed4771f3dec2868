#!/usr/bin/python3
"""python-can's socketcan interface (Debian python3-can) as a peer of walkerd's SocketCAN
transport on a real kernel CAN interface (vcan0 inside the test VM, tests/vm/): echoes, unchanged,
every extended frame with an identifier 0x1A______ until it receives 0x1AFFFFFF "STOP".
Writes READY_FILE once its socket is bound. Usage: python_can_socketcan_peer.py IFACE READY_FILE"""

import sys

import can


def main():
    iface, ready = sys.argv[1], sys.argv[2]
    bus = can.interface.Bus(interface="socketcan", channel=iface, can_filters=[
        {"can_id": 0x1A000000, "can_mask": 0x1F000000, "extended": True}])
    with open(ready, "w") as f:
        f.write("ready\n")
    echoed = 0
    while True:
        m = bus.recv(timeout=300)
        if m is None:
            print("python-can socketcan peer: no STOP within 300 s")
            return 1
        if m.arbitration_id == 0x1AFFFFFF and bytes(m.data) == b"STOP":
            break
        bus.send(can.Message(arbitration_id=m.arbitration_id, is_extended_id=m.is_extended_id,
                             is_remote_frame=m.is_remote_frame, dlc=m.dlc,
                             data=None if m.is_remote_frame else bytes(m.data)))
        echoed += 1
    bus.shutdown()
    print(f"python-can socketcan peer: echoed {echoed} frames")
    return 0


if __name__ == "__main__":
    sys.exit(main())
