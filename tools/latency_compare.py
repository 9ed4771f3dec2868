#!/usr/bin/python3
"""The live loop's wake-up lateness next to cyclictest's (issue 11), in one run.

For each loop rate (100, 400, 1000 Hz) and each load (idle; one core kept busy by a spinning
process), runs cyclictest (Debian's rt-tests) and walkerd — against walkersim over ptys and UDP, armed and
in TRACK — in alternating rounds (4 × 15 s each by default), the same way: one thread, SCHED_FIFO
at the same priority, the same period, the same duration, no CPU affinity. Prints a table of
p50 / p99 / max lateness (the median round's p50 and p99, the largest max) and the ratio of
walkerd's p99 to cyclictest's; --json writes the numbers.

Usage: /usr/bin/python3 tools/latency_compare.py [--bin build/bin] [--config config/walkerd.toml]
           [--seconds 60] [--rounds 4] [--rates 100 400 1000] [--priority 80]
           [--json out.json]
Needs root (SCHED_FIFO, mlockall) and cyclictest (apt-get install rt-tests).
"""
import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

from walker_rig import device_args, free_udp_port, start_walkersim


def percentile(hist, p):
    """Nearest-rank p-th percentile of a {microseconds: count} histogram."""
    n = sum(hist.values())
    rank = max(1, -(-p * n // 100))
    seen = 0
    for us in sorted(hist):
        seen += hist[us]
        if seen >= rank:
            return us
    return max(hist)


def cyclictest(period_us, seconds, priority):
    """cyclictest's own histogram (1 µs buckets) for one thread."""
    with tempfile.NamedTemporaryFile("r", suffix=".hist") as f:
        cmd = ["cyclictest", "-m", "-q", "-t", "1", "-p", str(priority), "-i", str(period_us),
               "-D", str(seconds), "-h", "100000", "--histfile", f.name]
        subprocess.run(cmd, check=True, capture_output=True)
        hist = {}
        overflow_max = None
        for line in f.read().splitlines():
            if line.startswith("#"):
                m = re.match(r"# Max Latencies: (\d+)", line)
                if m:
                    overflow_max = int(m.group(1))
                continue
            parts = line.split()
            if len(parts) >= 2 and int(parts[1]) > 0:
                hist[int(parts[0])] = int(parts[1])
    return {"p50_us": percentile(hist, 50), "p99_us": percentile(hist, 99),
            "max_us": overflow_max if overflow_max is not None else max(hist)}


def pooled(rounds):
    """Median of the rounds' p50 and p99; the largest max."""
    def median(values):
        v = sorted(values)
        return (v[(len(v) - 1) // 2] + v[len(v) // 2]) / 2
    return {"p50_us": median(r["p50_us"] for r in rounds),
            "p99_us": median(r["p99_us"] for r in rounds),
            "max_us": max(r["max_us"] for r in rounds)}


def walkerd(bin_dir, cfg, rate, seconds, priority):
    """walkerd against walkersim for `seconds` at `rate`; its own lateness summary."""
    work = tempfile.mkdtemp(prefix="walkerd-latency-")
    port = free_udp_port()
    sim, _ = start_walkersim(bin_dir, cfg, work, port, seconds + 60)
    sock = os.path.join(work, "c.sock")
    model = os.path.join(os.path.dirname(os.path.abspath(cfg)), "fall_model.bin")
    d = subprocess.Popen(
        [os.path.join(bin_dir, "walkerd"), "--config", cfg, "--duration", str(seconds + 2),
         "--control-socket", sock, "--set", f"loop.rate_hz={float(rate)}",
         "--set", f'fall.model_file="{model}"', *device_args(work, port),
         # ACTIVE is not used here; its learning memory (12 000 samples) holds a 20 s repetition
         # only up to 600 Hz, and walkerd refuses a configuration that does not fit.
         "--set", "active.repetition_s=10.0",
         "--set", f"daemon.realtime.fifo_priority={priority}"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ctl = os.path.join(bin_dir, "walkerctl")
    for _ in range(300):
        if os.path.exists(sock):
            break
        time.sleep(0.05)
    time.sleep(1.0)
    for cmd in (["arm"], ["mode", "track"]):
        subprocess.run([ctl, "--socket", sock, *cmd], capture_output=True)
    out, err = d.communicate(timeout=seconds + 60)
    sim.send_signal(signal.SIGTERM)
    sim.wait(30)
    shutil.rmtree(work, ignore_errors=True)
    m = re.search(r"wake-up lateness p50 ([\d.]+) / p99 ([\d.]+) / max ([\d.]+) us", out)
    if not m or d.returncode != 0:
        sys.exit(f"walkerd at {rate} Hz: exit {d.returncode}\n{out}{err[-2000:]}")
    overruns = re.search(r"(\d+) overruns", out)
    return {"p50_us": float(m.group(1)), "p99_us": float(m.group(2)), "max_us": float(m.group(3)),
            "overruns": int(overruns.group(1)) if overruns else None,
            "mode_track": "IDLE -> TRACK" in out}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default="build/bin")
    ap.add_argument("--config", default="config/walkerd.toml")
    ap.add_argument("--seconds", type=int, default=60)
    ap.add_argument("--rates", type=int, nargs="+", default=[100, 400, 1000])
    ap.add_argument("--priority", type=int, default=80)
    ap.add_argument("--rounds", type=int, default=4,
                    help="alternating rounds of each program, --seconds in all")
    ap.add_argument("--json")
    args = ap.parse_args()
    if shutil.which("cyclictest") is None:
        sys.exit("cyclictest not found: apt-get install rt-tests (tools/install-deps.sh --with-latency)")
    results = []
    chunk = max(5, args.seconds // args.rounds)
    for load in ("idle", "one core loaded"):
        spinner = None
        if load != "idle":
            spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
        try:
            for rate in args.rates:
                period_us = round(1e6 / rate)
                # Alternating rounds: this VM's wake-up latency drifts by a factor of three from
                # one minute to the next, so two 60 s runs one after the other compare the
                # minutes more than the programs. The median round is compared.
                cs, ws = [], []
                for _ in range(args.rounds):
                    cs.append(cyclictest(period_us, chunk, args.priority))
                    ws.append(walkerd(args.bin, args.config, rate, chunk, args.priority))
                c, w = pooled(cs), pooled(ws)
                w["overruns"] = sum(x["overruns"] or 0 for x in ws)
                results.append({"load": load, "rate_hz": rate, "rounds": args.rounds,
                                "round_s": chunk, "cyclictest": c, "walkerd": w,
                                "cyclictest_rounds": cs, "walkerd_rounds": ws,
                                "p99_ratio": w["p99_us"] / max(c["p99_us"], 1)})
                r = results[-1]
                print(f"{load:16s} {rate:5d} Hz  cyclictest p50 {c['p50_us']:6.1f} p99 "
                      f"{c['p99_us']:6.1f} max {c['max_us']:7.1f} us   walkerd p50 {w['p50_us']:6.1f}"
                      f" p99 {w['p99_us']:6.1f} max {w['max_us']:7.1f} us  (overruns "
                      f"{w['overruns']})  p99 ratio {r['p99_ratio']:.2f}   rounds' p99: "
                      f"{' '.join(str(round(x['p99_us'])) for x in cs)} | "
                      f"{' '.join(str(round(x['p99_us'])) for x in ws)}", flush=True)
        finally:
            if spinner is not None:
                spinner.kill()
    with open("/proc/loadavg") as f:
        loadavg = f.read().strip()
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"seconds": args.seconds, "priority": args.priority, "loadavg_after": loadavg,
                       "results": results}, f, indent=2)
    print(f"load average after: {loadavg}")


if __name__ == "__main__":
    main()
