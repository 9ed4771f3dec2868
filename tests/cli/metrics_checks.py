#!/usr/bin/python3
"""walkerd's Prometheus textfile from the outside (issue 20; docs/metrics.md), one check per
invocation, each a ctest test:

  metrics BIN CFG DIR     walkerd --sim writes DIR/textfile/walkerd.prom every interval, 0644,
                          clean under `promtool check metrics`; Debian's node_exporter and
                          prometheus (tools/prometheus_probe.py, loopback ports) return its
                          walkerd_mode (TRACK) and walkerd_loop_overruns_total, the alert rules
                          evaluate, the scrape is clean under promtool too; SIGTERM: exit 0 and a
                          last file that says walkerd_running 0
  badfolder BIN CFG DIR   a textfile folder that is missing: one warning in the log however many
                          writes fail, each failure counted in walkerctl status, the loop in TRACK
                          and cycling all along; the folder made: the file is written, the
                          recovery logged, the failures counted in it

Exit 77 (skipped) when `metrics` finds promtool, prometheus or prometheus-node-exporter missing.
"""
import os
import re
import shutil
import stat
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(ROOT, "tools"))
from walkerd_checks import Daemon, fail, status, wait_for  # noqa: E402
from prometheus_probe import probe  # noqa: E402

RULES = os.path.join(ROOT, "config", "prometheus", "walkerd.rules.yml")


def read(path):
    try:
        with open(path) as f:
            return f.read()
    except FileNotFoundError:
        return ""


def value(text, series):
    m = re.search("^" + re.escape(series) + r" (\S+)$", text, re.M)
    return float(m.group(1)) if m else None


def promtool_clean(path, what):
    with open(path) as f:
        r = subprocess.run(["promtool", "check", "metrics"], stdin=f, capture_output=True,
                           text=True, timeout=60)
    if r.returncode != 0 or r.stdout.strip() or r.stderr.strip():
        fail(f"promtool check metrics on {what}: exit {r.returncode}: {r.stdout}{r.stderr}")
    print(f"promtool check metrics {what}: exit 0, no output")


def start(bin_dir, cfg, work, textfile, name):
    return Daemon(bin_dir, ["--config", cfg, "--sim", "--duration", "600",
                            "--control-socket", os.path.join(work, f"{name}.sock"),
                            "--set", f'daemon.metrics.textfile_dir="{textfile}"',
                            "--set", "daemon.metrics.interval_s=0.2",
                            "--set", "supervisor.auto_arm=true",
                            "--set", 'supervisor.start_mode="track"'], work, name)


def check_metrics(bin_dir, cfg, work):
    textfile = os.path.join(work, "textfile")
    shutil.rmtree(textfile, ignore_errors=True)
    os.makedirs(textfile)
    prom = os.path.join(textfile, "walkerd.prom")
    sock = os.path.join(work, "metrics.sock")
    d = start(bin_dir, cfg, work, textfile, "metrics")
    try:
        wait_for(lambda: value(read(prom), 'walkerd_mode{mode="track"}') == 1.0,
                 "walkerd.prom saying TRACK")
        first = value(read(prom), "walkerd_loop_cycles_total")
        wait_for(lambda: (value(read(prom), "walkerd_loop_cycles_total") or 0) > first,
                 "walkerd.prom written again")
        mode = stat.S_IMODE(os.stat(prom).st_mode)
        if mode != 0o644:
            fail(f"walkerd.prom has mode {oct(mode)}, not 0644")
        leftovers = sorted(set(os.listdir(textfile)) - {"walkerd.prom"})
        if leftovers:
            fail(f"more than walkerd.prom in the folder: {leftovers}")
        snapshot = os.path.join(work, "walkerd.prom")
        shutil.copy(prom, snapshot)  # the file as it was, for promtool and the report
        promtool_clean(snapshot, "walkerd.prom")
        m = status(bin_dir, sock)["metrics"]
        if m["textfile"] != prom or m["written"] < 2 or m["write_failures"] != 0 or m["failing"]:
            fail(f"walkerctl status: {m}")
        print(f"walkerctl status: metrics {m}")
        scrape = os.path.join(work, "scrape.prom")
        ok, line = probe(textfile, work=os.path.join(work, "prometheus"), rules=RULES,
                         expect_mode="track", scrape_out=scrape)
        print(line)
        if not ok:
            fail(line)
        promtool_clean(scrape, "on node_exporter's scrape")
    finally:
        rc = d.stop()
    if rc != 0:
        fail(f"SIGTERM: exit {rc}: {d.log()[-3000:]}")
    last = read(prom)
    if value(last, "walkerd_running") != 0.0 or value(last, 'walkerd_mode{mode="idle"}') != 1.0:
        fail(f"the last file does not say walkerd stopped in IDLE:\n{last}")
    print("last file: walkerd_running 0, walkerd_mode idle")


def check_badfolder(bin_dir, cfg, work):
    textfile = os.path.join(work, "missing")
    shutil.rmtree(textfile, ignore_errors=True)
    sock = os.path.join(work, "badfolder.sock")
    d = start(bin_dir, cfg, work, textfile, "badfolder")
    try:
        wait_for(lambda: os.path.exists(sock), "the control socket")
        wait_for(lambda: status(bin_dir, sock).get("mode") == "TRACK", "TRACK")
        wait_for(lambda: status(bin_dir, sock)["metrics"]["write_failures"] >= 10,
                 "ten failed writes")
        s = status(bin_dir, sock)
        wait_for(lambda: status(bin_dir, sock)["loop"]["cycles"] > s["loop"]["cycles"] + 100,
                 "the loop cycling on")
        s = status(bin_dir, sock)
        if s["mode"] != "TRACK" or not s["metrics"]["failing"]:
            fail(f"mode {s['mode']}, metrics {s['metrics']}")
        said = [line for line in d.log().splitlines() if "metrics: cannot write" in line]
        if len(said) != 1 or "No such file or directory" not in said[0]:
            fail(f"{len(said)} warnings for {s['metrics']['write_failures']} failed writes: {said}")
        print(f"{s['metrics']['write_failures']} failed writes, one warning: {said[0]}")
        os.makedirs(textfile)
        prom = os.path.join(textfile, "walkerd.prom")
        wait_for(lambda: value(read(prom), "walkerd_metrics_write_failures_total"),
                 "walkerd.prom once the folder is there")
        wait_for(lambda: "written again after" in d.log(), "the recovery in the log")
        after = status(bin_dir, sock)
        counted = value(read(prom), "walkerd_metrics_write_failures_total")
        if after["metrics"]["failing"] or counted < 10 or after["mode"] != "TRACK":
            fail(f"after the folder came: {after['metrics']}, in the file {counted}, "
                 f"mode {after['mode']}")
        print(f"folder made: written, {counted:.0f} failures in the file, mode {after['mode']}")
    finally:
        rc = d.stop()
    if rc != 0:
        fail(f"SIGTERM: exit {rc}: {d.log()[-3000:]}")


def main():
    check, bin_dir, cfg, work = sys.argv[1:5]
    needed = ["promtool", "prometheus", "prometheus-node-exporter"] if check == "metrics" else []
    missing = [p for p in needed if shutil.which(p) is None]
    if missing:
        print(f"SKIPPED: {', '.join(missing)} not installed (Debian packages prometheus, "
              "prometheus-node-exporter; tools/install-deps.sh)")
        sys.exit(77)
    os.makedirs(work, exist_ok=True)
    if check == "metrics":
        check_metrics(bin_dir, cfg, work)
    elif check == "badfolder":
        check_badfolder(bin_dir, cfg, work)
    else:
        fail(f"unknown check {check}")
    print("ok")


if __name__ == "__main__":
    main()
