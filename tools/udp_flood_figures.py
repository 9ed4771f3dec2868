#!/usr/bin/python3
"""Availability under a datagram flood (issue 22): walkerd in TRACK against walkersim, the
camera and IR named (hal.udp.camera = hal.udp.ir = walkersim's 127.0.0.1, so they get their own
connected socket), while build/bin/udp-flood sends for --seconds at each --rates value

  other:  well-formed unauthenticated pose datagrams from 127.0.0.2 (an address no role names),
  camera: pose datagrams with a wrong HMAC from 127.0.0.1 — the camera's own address,

after a phase of the same length without a flood. Each phase on a walkerd (and walkersim) of its
own, so that walkerd's cumulative lateness histogram is that phase's. Per phase: the mode sampled
every 0.25 s (TRACK throughout?), the transitions (pose / speed timeouts, SAFE_STOPs), the loop's
wake-up lateness p50 / p99 / p99.9 / max over every cycle of the phase (`loop.lateness`) against
the unflooded phase's p99, and every flood datagram counted: sent == read and refused under the reason
(unknown_sender / bad_hmac) + dropped by the kernel (a full receive buffer) of that role.

  udp_flood_figures.py --bin build/bin --config config/walkerd.toml [--seconds 60]
      [--rates 50000,200000] [--json out.json] [--fifo 80] [--receiver-fifo N] [--pin]
Exit 0 when every phase kept TRACK with no timeout, counted every datagram and stayed within
1.5x the unflooded p99; 1 otherwise.
"""
import argparse
import json
import os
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
from udp_auth_figures import ctl, status  # noqa: E402
from walker_rig import device_args, free_udp_port, start_walkersim  # noqa: E402
from walker_udp_send import encode  # noqa: E402

STOPS = ("robot pose (camera) timeout", "patient speed (IR) timeout")


class ModeWatch(threading.Thread):
    """Samples the mode every 0.25 s; `seen` holds every mode of the phase."""

    def __init__(self, bin_dir, sock):
        super().__init__(daemon=True)
        self.bin, self.sock, self.seen, self.running = bin_dir, sock, set(), True

    def run(self):
        while self.running:
            try:
                self.seen.add(status(self.bin, self.sock)["mode"].lower())
            except (RowFailure, subprocess.TimeoutExpired):
                self.seen.add("no answer")
            time.sleep(0.25)


def role_counts(s, role, reason):
    r = s["inputs"]["udp"]["by_role"][role]
    return {"received": r["received"], "refused": r["rejected_by"][reason],
            "kernel_dropped": r["kernel_dropped"], "accepted": r["accepted"]}


def phase(a, sock, port, name, rate, source, kind, role, reason):
    before = status(a.bin, sock)
    watch = ModeWatch(a.bin, sock)
    watch.start()
    start_cycle = before["loop"]["cycles"]
    flood = None
    if rate > 0:
        pin = ["taskset", "-c", "0"] if a.pin else []
        p = subprocess.run([*pin, os.path.join(a.bin, "udp-flood"), "--to", f"127.0.0.1:{port}",
                            "--from", source, "--rate", str(rate), "--seconds", str(a.seconds),
                            "--kind", kind], capture_output=True, text=True,
                           timeout=a.seconds + HANG_GUARD_S)
        if p.returncode != 0:
            raise RowFailure(f"udp-flood: {p.stderr.strip()}")
        flood = json.loads(p.stdout)
        if role == "unknown":
            # The kernel reports a socket's drops with the next datagram it queues: one more
            # from the stranger's address once the flood is over (counted below).
            time.sleep(0.5)
            probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            probe.bind((source, 0))
            probe.sendto(encode("pose", 1, [0] * 6), ("127.0.0.1", port))
            flood["sent"] += 1
    else:
        time.sleep(a.seconds)
    time.sleep(1.0)  # the last datagrams read and counted
    watch.running = False
    watch.join()
    after = status(a.bin, sock)
    out = {"name": name, "rate": rate, "source": source, "modes": sorted(watch.seen),
           "cycles": after["loop"]["cycles"] - start_cycle,
           "overruns": after["loop"]["overruns"] - before["loop"]["overruns"],
           "stops": {c: after["transitions"].get(c, 0) - before["transitions"].get(c, 0)
                     for c in STOPS},
           "transitions": {k: v - before["transitions"].get(k, 0)
                           for k, v in after["transitions"].items()
                           if v != before["transitions"].get(k, 0)},
           "latched": after["latched_fault"]}
    if flood:
        b, c = role_counts(before, role, reason), role_counts(after, role, reason)
        d = {k: c[k] - b[k] for k in b}
        out["flood"] = flood
        out["counted"] = d
        out["all_counted"] = d["received"] + d["kernel_dropped"] >= flood["sent"] and \
            d["refused"] + d["kernel_dropped"] >= flood["sent"]
    return out


def start_rig(a, work):
    """walkersim and walkerd (the camera and IR named) in TRACK; (walkerd, walkersim, socket,
    port)."""
    port = free_udp_port()
    sim, _ = start_walkersim(a.bin, a.config, work, port, 0, HANG_GUARD_S)
    if a.pin:  # the devices and the network's interrupts on CPU 0, as on a walker set up so
        subprocess.run(["taskset", "-p", "-c", "0", str(sim.pid)], check=True,
                       capture_output=True)
    sock = os.path.join(work, "walkerd.sock")
    model = os.path.join(os.path.dirname(os.path.abspath(a.config)), "fall_model.bin")
    d = subprocess.Popen(
        [os.path.join(a.bin, "walkerd"), "--config", a.config, "--control-socket", sock,
         "--set", f'fall.model_file="{model}"', *device_args(work, port),
         "--set", 'hal.udp.camera="127.0.0.1"', "--set", 'hal.udp.ir="127.0.0.1"',
         "--set", f"daemon.realtime.fifo_priority={a.fifo}",
         "--set", f"hal.udp.receiver_priority={a.receiver_fifo}",
         "--set", f'daemon.flight_recorder=""',
         *(["--set", "daemon.realtime.cpu_affinity=[1]", "--set", "hal.udp.receiver_cpus=[0]"]
           if a.pin else [])],
        stdout=open(os.path.join(work, "walkerd.out"), "w"),
        stderr=open(os.path.join(work, "walkerd.err"), "w"))
    wait_for(lambda: os.path.exists(sock), "the control socket")
    wait_for(lambda: status(a.bin, sock).get("health") == "none", "fresh signed inputs")
    ctl(a.bin, sock, "arm")
    ctl(a.bin, sock, "mode", "track")
    wait_for(lambda: status(a.bin, sock)["mode"].lower() == "track", "TRACK")
    return d, sim, sock, port


def run(a):
    """Each phase on a walkerd of its own, so that its lateness histogram (status
    loop.lateness, cumulative since the start) is the phase's: p99 over every cycle of it."""
    out = {"machine": "the project's 2-core Debian 12 KVM guest", "seconds": a.seconds,
           "pinned": a.pin, "receiver_fifo": a.receiver_fifo, "phases": []}
    plan = [("unflooded", 0, "127.0.0.1", "bad-hmac", "camera", "bad_hmac")]
    for rate in a.rates:
        plan.append((f"other address {rate:.0f}/s", rate, "127.0.0.2", "unauthenticated",
                     "unknown", "unknown_sender"))
        plan.append((f"camera's address, bad HMAC {rate:.0f}/s", rate, "127.0.0.1",
                     "bad-hmac", "camera", "bad_hmac"))
    for name, rate, source, kind, role, reason in plan:
        work = tempfile.mkdtemp(prefix="walker_flood_")
        d, sim, sock, port = start_rig(a, work)
        try:
            p = phase(a, sock, port, name, rate, source, kind, role, reason)
            s = status(a.bin, sock)
            lat = s["loop"]["lateness"]
            p["lateness_us"] = {k: lat.get(k) for k in ("p50_us", "p99_us", "p999_us", "max_us")}
            p["lateness_cycles"] = lat.get("count")
            p["udp"] = s["inputs"]["udp"]
        finally:
            if d.poll() is None:
                d.send_signal(signal.SIGTERM)
                d.wait(HANG_GUARD_S)
            sim.send_signal(signal.SIGTERM)
            sim.wait(HANG_GUARD_S)
        p["walkerd_exit"] = d.returncode
        with open(os.path.join(work, "walkerd.err")) as f:
            p["walkerd_warnings"] = [ln.strip() for ln in f if "warn" in ln.lower()][:10]
        print(json.dumps({k: v for k, v in p.items() if k != "udp"}), flush=True)
        out["phases"].append(p)
    return out


def judge(out):
    base = out["phases"][0]["lateness_us"]["p99_us"]
    ok = True
    for p in out["phases"]:
        p["worst_p99_us"] = p["lateness_us"]["p99_us"]
        p["ratio"] = p["worst_p99_us"] / base if base else None
        good = (p["modes"] == ["track"] and sum(p["stops"].values()) == 0 and
                not p["transitions"] and p["latched"] is None and (p["ratio"] or 0) <= 1.5 and
                p.get("all_counted", True) and p["walkerd_exit"] == 0)
        p["ok"] = good
        ok = ok and good
    return ok


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--config", required=True)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--rates", default="50000,200000")
    ap.add_argument("--fifo", type=int, default=80, help="daemon.realtime.fifo_priority")
    ap.add_argument("--receiver-fifo", type=int, default=None,
                    help="hal.udp.receiver_priority (default: --fifo - 10; 0: normal scheduling)")
    ap.add_argument("--pin", action="store_true",
                    help="the loop alone on CPU 1; the receiver, walkersim and the flood on CPU 0 "
                         "(as a walker whose network interrupts are kept off the loop's CPU)")
    ap.add_argument("--json", help="write the figures here")
    a = ap.parse_args()
    a.rates = [float(r) for r in a.rates.split(",") if r]
    if a.receiver_fifo is None:
        a.receiver_fifo = max(0, a.fifo - 10)
    try:
        out = run(a)
    except RowFailure as e:
        print(f"FAIL: {e}")
        return 1
    ok = judge(out)
    for p in out["phases"]:
        print(f"{p['name']:38s} modes {','.join(p['modes']):12s} stops {sum(p['stops'].values())} "
              f"p99 {p['worst_p99_us']:.0f} us (x{p['ratio'] or 0:.2f}) "
              f"counted {p.get('counted', '-')} sent {p.get('flood', {}).get('sent', '-')} "
              f"{'ok' if p['ok'] else 'FAIL'}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=2)
    print("ok" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
