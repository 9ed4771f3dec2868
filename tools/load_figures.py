#!/usr/bin/python3
"""The loop's timing under load (issue 22): walkerd in TRACK against walkersim for --seconds per
case, at 100 Hz and 400 Hz, idle and with every core busy and memory under pressure
(`stress-ng --cpu N --vm 1 --vm-bytes 25% --vm-keep`, N = the machine's cores, Debian's
stress-ng), each with SCHED_FIFO and CPU pinning (the loop on the last CPU), SCHED_FIFO alone,
and normal scheduling. Per case: overruns (cycles late by > 1 period or computing > 1 period),
the wake-up lateness p50 / p99 / p99.9 / max of the whole case (walkerctl status
loop.lateness, cumulative, reset by starting walkerd anew for each case), and the mode kept.

  load_figures.py --bin build/bin --config config/walkerd.toml [--seconds 30] [--json out.json]
Reports; judges nothing (exit 0 unless a run could not be made).
"""
import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from fault_matrix import HANG_GUARD_S, wait_for  # noqa: E402
from udp_auth_figures import ctl, status  # noqa: E402
from walker_rig import device_args, free_udp_port, start_walkersim  # noqa: E402


def one(a, rate, sched, load):
    work = tempfile.mkdtemp(prefix="walker_load_")
    port = free_udp_port()
    sim, _ = start_walkersim(a.bin, a.config, work, port, 0, HANG_GUARD_S,
                             extra=["--set", f"loop.rate_hz={rate}.0"])
    sock = os.path.join(work, "walkerd.sock")
    cpus = os.cpu_count()
    sets = {"fifo+pinned": [f"daemon.realtime.fifo_priority=80",
                            f"daemon.realtime.cpu_affinity=[{cpus - 1}]",
                            f"hal.udp.receiver_cpus=[{max(0, cpus - 2)}]"],
            "fifo": ["daemon.realtime.fifo_priority=80"],
            "normal": ["daemon.realtime.fifo_priority=0", "hal.udp.receiver_priority=0"]}[sched]
    model = os.path.join(os.path.dirname(os.path.abspath(a.config)), "fall_model.bin")
    d = subprocess.Popen(
        [os.path.join(a.bin, "walkerd"), "--config", a.config, "--control-socket", sock,
         "--set", f'fall.model_file="{model}"', "--set", f"loop.rate_hz={rate}.0",
         *device_args(work, port), *sum((["--set", s] for s in sets), [])],
        stdout=open(os.path.join(work, "walkerd.out"), "w"),
        stderr=open(os.path.join(work, "walkerd.err"), "w"))
    stress = None
    try:
        wait_for(lambda: os.path.exists(sock), "the control socket")
        wait_for(lambda: status(a.bin, sock).get("health") == "none",
                 "fresh inputs")
        ctl(a.bin, sock, "arm")
        ctl(a.bin, sock, "mode", "track")
        if load:
            stress = subprocess.Popen(["stress-ng", "--cpu", str(cpus), "--vm", "1",
                                       "--vm-bytes", "25%", "--vm-keep", "--timeout",
                                       f"{a.seconds + 5:.0f}s", "--quiet"])
        before = status(a.bin, sock)
        time.sleep(a.seconds)
        s = status(a.bin, sock)
    finally:
        if stress is not None and stress.poll() is None:
            stress.send_signal(signal.SIGTERM)
            stress.wait(HANG_GUARD_S)
        if d.poll() is None:
            d.send_signal(signal.SIGTERM)
            d.wait(HANG_GUARD_S)
        sim.send_signal(signal.SIGTERM)
        sim.wait(HANG_GUARD_S)
    lat = s["loop"]["lateness"]
    return {"rate_hz": rate, "scheduling": sched, "load": load,
            "cycles": s["loop"]["cycles"] - before["loop"]["cycles"],
            "overruns": s["loop"]["overruns"] - before["loop"]["overruns"],
            "mode": s["mode"], "p50_us": lat.get("p50_us"), "p99_us": lat.get("p99_us"),
            "p999_us": lat.get("p999_us"), "max_us": lat.get("max_us")}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--config", required=True)
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--rates", default="100,400")
    ap.add_argument("--json")
    a = ap.parse_args()
    out = []
    for rate in [int(r) for r in a.rates.split(",")]:
        for load in (False, True):
            for sched in ("fifo+pinned", "fifo", "normal"):
                r = one(a, rate, sched, load)
                print(json.dumps(r), flush=True)
                out.append(r)
    print(f"{'rate':>5} {'load':>5} {'scheduling':12} {'cycles':>7} {'overruns':>8} "
          f"{'p50 us':>8} {'p99 us':>8} {'p99.9 us':>9} {'max us':>9} mode")
    for r in out:
        print(f"{r['rate_hz']:>5} {'busy' if r['load'] else 'idle':>5} {r['scheduling']:12} "
              f"{r['cycles']:>7} {r['overruns']:>8} {r['p50_us']:>8.0f} {r['p99_us']:>8.0f} "
              f"{r['p999_us']:>9.0f} {r['max_us']:>9.0f} {r['mode']}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"machine": "the project's 2-core Debian 12 KVM guest", "cases": out}, f,
                      indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
