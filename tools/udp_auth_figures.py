#!/usr/bin/python3
"""walkerd's UDP authentication under attack (issue 13): walkerd with hal.udp.hmac_key_file set,
in TRACK on walkersim's signed datagrams (relayed through this tool, which keeps them to
replay), receives

  1. a flood of --flood-rate (50 000) unauthenticated datagrams/s from one sender for two
     lateness windows: the loop's p99 wake-up lateness of the windows during the flood beside
     the windows before it (status loop.lateness_window, 1000 cycles each), in the same run;
  2. 10 000 unauthenticated datagrams (well-formed, no HMAC),
  3. 10 000 replayed datagrams (walkersim's own, already delivered once),
  4. 10 000 spoofed datagrams (well-formed, HMAC flag set, a tag made with the wrong key) —
     last (until issue 22 they were a checksum-error storm that stopped the walker; now an
     attack counter, docs/daemon.md "The network off the loop");

each of 2–4 paced at --rate and never more than 100 datagrams ahead of what walkerd has
counted, so that the kernel's socket buffer drops none even when the machine stalls walkerd,
and every one must be rejected and counted under its reason in `walkerctl status`
(inputs.udp.rejected_by).

  udp_auth_figures.py --bin build/bin --config config/walkerd.toml [--json out.json]
Exit 0 when 100 % were rejected and counted and the flood's p99 is within 1.5x; 1 otherwise.
"""
import argparse
import collections
import json
import os
import secrets
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from fault_matrix import HANG_GUARD_S, RowFailure, wait_for  # noqa: E402
from walker_rig import device_args, free_udp_port, start_walkersim  # noqa: E402
from walker_udp_send import encode  # noqa: E402

WINDOW = 1000  # walkerd's LoopRunner::kWindowCycles


class Relay(threading.Thread):
    """walkersim → walkerd, keeping what passed (the replay attacker's capture)."""

    def __init__(self, to_port):
        super().__init__(daemon=True)
        self.rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.rx.bind(("127.0.0.1", 0))
        self.rx.settimeout(0.2)
        self.tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.to = ("127.0.0.1", to_port)
        self.port = self.rx.getsockname()[1]
        self.captured = collections.deque(maxlen=20000)
        self.forwarded = 0
        self.running = True

    def run(self):
        while self.running:
            try:
                d = self.rx.recv(2048)
            except socket.timeout:
                continue
            self.tx.sendto(d, self.to)
            self.forwarded += 1
            self.captured.append(d)


def ctl(bin_dir, sock, *args):
    r = subprocess.run([os.path.join(bin_dir, "walkerctl"), "--socket", sock, *args],
                       capture_output=True, text=True, timeout=30)
    if r.returncode != 0:
        raise RowFailure(f"walkerctl {' '.join(args)}: {r.stderr.strip()}")
    return r.stdout


def status(bin_dir, sock):
    return json.loads(ctl(bin_dir, sock, "status", "--json"))


BATCH = 100  # datagrams in flight at most: far below what the socket's receive buffer holds


def paced(sock, to, datagrams, rate, counted):
    """Sends at most `rate`/s, and never more than BATCH ahead of what walkerd has counted
    (`counted()`), so that a machine that stalls walkerd cannot make the kernel drop any: each
    datagram sent reaches walkerd. Returns when all are sent (the last batch maybe uncounted)."""
    t0 = time.monotonic()
    for i in range(0, len(datagrams), BATCH):
        wait_for(lambda: counted() >= i, "walkerd to count the previous batch")
        for j, d in enumerate(datagrams[i:i + BATCH]):
            sock.sendto(d, to)
            if rate > 0 and j % 10 == 9:
                time.sleep(max(0.0, t0 + (i + j + 1) / rate - time.monotonic()))


def flood_child(port, rate, seconds):
    """The flood sender, a process of its own: bursts every millisecond at `rate`, of
    unauthenticated datagrams (issue 13's figure; issue 22's floods, bad tags included, are
    tools/udp_flood_figures.py's)."""
    d = encode("pose", 1, [0, 0, 0, 0, 0, 0])
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    to = ("127.0.0.1", port)
    t0 = time.monotonic()
    sent = 0
    while True:
        now = time.monotonic()
        if now - t0 >= seconds:
            break
        due = int((now - t0) * rate)
        while sent < due:
            try:
                s.sendto(d, to)
            except (BlockingIOError, OSError):
                pass
            sent += 1
        time.sleep(0.0005)
    elapsed = time.monotonic() - t0
    print(json.dumps({"sent": sent, "seconds": elapsed, "rate": sent / elapsed}))


def windows_between(bin_dir, sock, first_cycle, count):
    """Waits for `count` lateness windows that begin at or after `first_cycle`; returns them."""
    got = {}
    while len(got) < count:
        w = status(bin_dir, sock)["loop"]["lateness_window"]
        if w["end_cycle"] - WINDOW >= first_cycle and w["end_cycle"] not in got:
            got[w["end_cycle"]] = w["timing"]
        time.sleep(0.2)
    return got


def run(a):
    work = tempfile.mkdtemp(prefix="walker_auth_")
    # The rig's key (WORK/udp.key, made by walkerctl udp-key): start_walkersim signs with it and
    # device_args gives it to walkerd. The spoofer signs with another.
    wrong = secrets.token_bytes(32)
    port = free_udp_port()
    relay = Relay(port)
    relay.start()
    # walkersim sends to the relay (its hal.udp.bind here), the relay to walkerd's port.
    sim, _ = start_walkersim(a.bin, a.config, work, relay.port, 0, HANG_GUARD_S)
    sock = os.path.join(work, "walkerd.sock")
    model = os.path.join(os.path.dirname(os.path.abspath(a.config)), "fall_model.bin")
    d = subprocess.Popen(
        [os.path.join(a.bin, "walkerd"), "--config", a.config, "--control-socket", sock,
         "--set", f'fall.model_file="{model}"', *device_args(work, port)],
        stdout=open(os.path.join(work, "walkerd.out"), "w"),
        stderr=open(os.path.join(work, "walkerd.err"), "w"))
    out = {"machine": "the project's 2-core Debian 12 KVM guest", "rate": a.rate}
    try:
        wait_for(lambda: os.path.exists(sock), "the control socket")
        wait_for(lambda: status(a.bin, sock).get("health") == "none", "fresh signed inputs")
        ctl(a.bin, sock, "arm")
        ctl(a.bin, sock, "mode", "track")
        start = status(a.bin, sock)["loop"]["cycles"]
        unloaded = windows_between(a.bin, sock, start, a.windows)

        tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        to = ("127.0.0.1", port)
        seq0 = int(time.time() * 1000)
        attacks = {
            "spoofed": ([encode("pose", seq0 + i, [0, 0, 0, 0, 0, 0], wrong) for i in range(a.count)],
                        ["bad_hmac"]),
            "unauthenticated": ([encode("pose", seq0 + i, [0, 0, 0, 0, 0, 0]) for i in range(a.count)],
                                ["missing_hmac"]),
        }
        # The flood first, while the walker tracks; the spoofed datagrams last.
        flood_start = status(a.bin, sock)["loop"]["cycles"]
        seconds = a.windows * WINDOW / 100.0 + 3.0
        child = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--flood-child",
                                  str(port), str(a.flood_rate), str(seconds)],
                                 stdout=subprocess.PIPE, text=True)
        flooded = windows_between(a.bin, sock, flood_start + 50, a.windows)
        out["flood"] = json.loads(child.communicate(timeout=seconds + HANG_GUARD_S)[0])
        s = status(a.bin, sock)
        out["mode_after_flood"] = s["mode"]
        out["unloaded_windows"] = unloaded
        out["flood_windows"] = flooded

        for name in ("unauthenticated", "replayed", "spoofed"):
            if name == "replayed":
                # Each captured datagram (already delivered once) replayed, the capture cycled
                # through as often as it takes to make the count.
                captured = list(relay.captured)
                if not captured:
                    raise RowFailure("no datagram captured to replay")
                attacks[name] = ((captured * (a.count // len(captured) + 1))[:a.count],
                                 ["replayed", "out_of_order"])
            datagrams, reasons = attacks[name]
            before = status(a.bin, sock)["inputs"]["udp"]
            fwd_before = relay.forwarded

            def counted(u):
                return sum(u["rejected_by"][r] - before["rejected_by"][r] for r in reasons)

            paced(tx, to, datagrams, a.rate, lambda: counted(status(a.bin, sock)["inputs"]["udp"]))

            # Done when all are counted (a datagram lost or accepted instead never is: the hang
            # guard then ends the wait and the figures show the shortfall).
            try:
                wait_for(lambda: counted(status(a.bin, sock)["inputs"]["udp"]) >= len(datagrams),
                         f"walkerd to count the {name} datagrams", timeout=HANG_GUARD_S / 2)
            except RowFailure:
                pass
            time.sleep(0.3)  # a few more cycles: anything counted twice would show now
            after = status(a.bin, sock)["inputs"]["udp"]
            # Read after the status: every datagram walkerd accepted so far was relayed by then.
            forwarded_total = relay.forwarded
            genuine = forwarded_total - fwd_before
            rejected = counted(after)
            accepted = after["accepted"] - before["accepted"]
            out[name] = {"sent": len(datagrams), "rejected": rejected,
                         "accepted_total": after["accepted"], "forwarded_total": forwarded_total,
                         "by": {r: after["rejected_by"][r] - before["rejected_by"][r] for r in reasons},
                         "genuine_forwarded": genuine, "accepted": accepted,
                         "received": after["received"] - before["received"]}
            print(f"{name}: {json.dumps(out[name])}", flush=True)

        s = status(a.bin, sock)
        out["mode_after"] = s["mode"]
        out["latched"] = s["latched_fault"]
        out["cumulative_lateness"] = s["loop"]["lateness"]
        out["overruns"] = s["loop"]["overruns"]
    finally:
        if d.poll() is None:
            d.send_signal(signal.SIGTERM)
            d.wait(HANG_GUARD_S)
        sim.send_signal(signal.SIGTERM)
        sim.wait(HANG_GUARD_S)
        relay.running = False
    p99 = lambda ws: max(w["p99_us"] for w in ws.values())  # noqa: E731
    out["unloaded_p99_us"] = p99(out["unloaded_windows"])
    out["flood_p99_us"] = p99(out["flood_windows"])
    out["ratio"] = out["flood_p99_us"] / out["unloaded_p99_us"]
    out["walkerd_exit"] = d.returncode
    return out


def judge(out, flood_rate):
    """100 % of each attack rejected and counted, nothing but genuine datagrams accepted, the
    flood at its rate, and the flood's p99 lateness within 1.5x of the unloaded one."""
    # Nothing but walkersim's datagrams accepted: walkerd's total accepted never exceeds what
    # the relay had forwarded (the per-phase figures differ by the datagrams in flight).
    ok = all(out[n]["rejected"] == out[n]["sent"] and
             out[n]["accepted_total"] <= out[n]["forwarded_total"]
             for n in ("spoofed", "unauthenticated", "replayed"))
    # The mode after the flood is reported, not judged: the acceptance is the loop's timing;
    # docs/fault_matrix.md says why a flood on the inputs' port starves them (a SAFE_STOP).
    return ok and out["flood"]["rate"] >= flood_rate * 0.98 and out["ratio"] <= 1.5


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--flood-child":
        flood_child(int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]))
        return 0
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--config", required=True)
    ap.add_argument("--count", type=int, default=10000)
    ap.add_argument("--rate", type=float, default=1000.0, help="attack datagrams per second")
    ap.add_argument("--flood-rate", type=float, default=50000.0)
    ap.add_argument("--windows", type=int, default=2, help="lateness windows per phase")
    ap.add_argument("--json", help="write the figures here")
    a = ap.parse_args()
    try:
        out = run(a)
    except RowFailure as e:
        print(f"FAIL: {e}")
        return 1
    print(json.dumps(out, indent=2))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=2)
    ok = judge(out, a.flood_rate)
    print("ok" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
