#!/usr/bin/python3
"""Send walkerd speed/pose datagrams (docs/protocols.md, "Speed and pose datagram") — for people
wiring a real IR patient-speed sensor or camera tracker to walkerd. Standard library only.

  walker_udp_send.py speed 0.3 0.0 0.0                    # one patient-speed datagram
  walker_udp_send.py pose 20 0 0.785 0 0.25 0 --rate 100 --count 500
  my_tracker | walker_udp_send.py --stdin --key-file /etc/walkerd/udp.key
      (lines "speed VX VY WZ" or "pose X Y THETA VX VY WZ", world frame, SI units)

Sequence numbers start from the wall clock in milliseconds (mod 2^32) unless --sequence is
given, so a restarted sender keeps counting upwards and walkerd's anti-replay window accepts it
at once. Each message type has its own sequence."""

import argparse
import hashlib
import hmac
import math
import socket
import struct
import sys
import time
import zlib

MAGIC = b"WLKR"
VERSION = 1
TYPES = {"speed": (1, 3), "pose": (2, 6)}  # name: (type byte, number of float64 values)
FLAG_HMAC = 0x01


def encode(kind, sequence, values, key=None, sender_time_ns=None):
    type_byte, count = TYPES[kind]
    if len(values) != count:
        raise ValueError(f"{kind} takes {count} values, got {len(values)}")
    if not all(math.isfinite(v) for v in values):
        raise ValueError("values must be finite")
    if sender_time_ns is None:
        sender_time_ns = time.monotonic_ns()
    payload = struct.pack(f"<{count}d", *values)
    header = MAGIC + struct.pack("<BBBBIq", VERSION, type_byte, FLAG_HMAC if key else 0,
                                 len(payload), sequence & 0xFFFFFFFF, sender_time_ns)
    body = header + payload
    body += struct.pack("<I", zlib.crc32(body))
    if key:
        body += hmac.new(key, body, hashlib.sha256).digest()
    return body


def read_key(path):
    text = "".join(open(path).read().split())
    key = bytes.fromhex(text)
    if len(key) < 16:
        raise ValueError(f"{path}: the key must be at least 16 bytes (32 hex digits)")
    return key


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("kind", nargs="?", choices=sorted(TYPES))
    p.add_argument("values", nargs="*", type=float)
    p.add_argument("--to", default="127.0.0.1:47800", help="walkerd's hal.udp.bind")
    p.add_argument("--key-file", help="HMAC-SHA256 key as hex text (walkerd's hal.udp.hmac_key_file)")
    p.add_argument("--rate", type=float, default=0.0, help="datagrams per second when repeating")
    p.add_argument("--count", type=int, default=1, help="how many to send")
    p.add_argument("--sequence", type=int, help="first sequence number")
    p.add_argument("--stdin", action="store_true", help="send one datagram per input line")
    a = p.parse_args()
    host, port = a.to.rsplit(":", 1)
    key = read_key(a.key_file) if a.key_file else None
    start = a.sequence if a.sequence is not None else time.time_ns() // 1_000_000
    sequence = {kind: start for kind in TYPES}
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

    def send(kind, values):
        sock.sendto(encode(kind, sequence[kind], values, key), (host, int(port)))
        sequence[kind] += 1

    if a.stdin:
        for n, line in enumerate(sys.stdin, 1):
            words = line.split()
            if not words:
                continue
            try:
                if words[0] not in TYPES:
                    raise ValueError(f"unknown kind {words[0]!r} (speed, pose)")
                send(words[0], [float(w) for w in words[1:]])
            except ValueError as e:
                print(f"walker_udp_send: line {n}: {e}", file=sys.stderr)
                return 2
        return 0
    if a.kind is None:
        p.error("give a kind (speed, pose) and its values, or --stdin")
    t0 = time.monotonic()
    for i in range(a.count):
        try:
            send(a.kind, a.values)
        except ValueError as e:
            print(f"walker_udp_send: {e}", file=sys.stderr)
            return 2
        if a.rate > 0:
            time.sleep(max(0.0, t0 + (i + 1) / a.rate - time.monotonic()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
