#!/usr/bin/python3
"""walkerd's metrics through the real Prometheus pipeline (docs/metrics.md): starts Debian's
prometheus-node-exporter on the textfile folder and prometheus scraping it every second (both on
loopback ports of their own, in a scratch folder), waits until Prometheus answers walkerd_mode and
walkerd_loop_overruns_total over its HTTP API, and prints one line: PASS or FAIL with the values
or the reason. Exit 0 on PASS, 1 on FAIL, 77 when a program is missing.

    tools/prometheus_probe.py [--textfile-dir DIR] [--rules FILE] [--expect-mode MODE]
                              [--node-exporter-url URL] [--scrape-out FILE] [--work DIR]

--textfile-dir defaults to node_exporter's own (/var/lib/prometheus/node-exporter, where the
walkerd package links walkerd.prom), so inside a booted system with walkerd running the bare
command checks the whole installed path. --node-exporter-url uses a node_exporter that already
runs (Debian's service: http://127.0.0.1:9100) instead of starting one. --rules loads the alert
rules too, and they must evaluate without error. --scrape-out saves node_exporter's /metrics as
Prometheus read it (for `promtool check metrics`).

Self-contained (the Python standard library only), so the system test can copy it anywhere;
probe() is the same check for a caller in Python. It starts no service of the system and stops
the processes it started (by their pid).
"""
import argparse
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.parse
import urllib.request

NODE_EXPORTER = "prometheus-node-exporter"  # Debian's name of node_exporter
PROMETHEUS = "prometheus"
MODES = 5  # walkerd_mode's series: idle, track, fall_guard, active, safe_stop


class ProbeFailure(Exception):
    pass


def free_port():
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def get(url, timeout=5.0):
    with urllib.request.urlopen(url, timeout=timeout) as r:
        return r.read().decode()


def until(what, fn, deadline, procs):
    """fn()'s first true value before the deadline (polled every 0.2 s); a started process that
    exits, or the deadline, fails the probe naming `what`."""
    last = None
    while time.monotonic() < deadline:
        for name, p, log in procs:
            if p.poll() is not None:
                raise ProbeFailure(f"{name} exited ({p.returncode}) while waiting for {what}: "
                                   f"{tail(log)}")
        try:
            value = fn()
            if value:
                return value
        except (urllib.error.URLError, ConnectionError, OSError, ValueError, KeyError) as e:
            last = e
        time.sleep(0.2)
    raise ProbeFailure(f"timed out waiting for {what}" + (f" (last error: {last})" if last else ""))


def tail(path, n=600):
    try:
        with open(path, errors="replace") as f:
            return f.read()[-n:].strip()
    except OSError:
        return ""


def query(prometheus, expr):
    body = json.loads(get(f"{prometheus}/api/v1/query?" + urllib.parse.urlencode({"query": expr})))
    if body.get("status") != "success":
        raise ValueError(f"query {expr}: {body}")
    return body["data"]["result"]


def start(name, args, work, procs):
    log = os.path.join(work, f"{name}.log")
    with open(log, "w") as out:
        p = subprocess.Popen(args, stdout=out, stderr=subprocess.STDOUT, cwd=work)
    procs.append((name, p, log))


def stop(procs):
    for _, p, _ in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    for _, p, _ in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def probe(textfile_dir="/var/lib/prometheus/node-exporter", work=None, rules=None,
          expect_mode=None, node_exporter_url=None, scrape_out=None, timeout=90.0):
    """Returns (ok, line): the PASS or FAIL line the command prints."""
    own_work = work is None
    work = work or tempfile.mkdtemp(prefix="walkerd-prometheus-")
    os.makedirs(work, exist_ok=True)
    shutil.rmtree(os.path.join(work, "tsdb"), ignore_errors=True)  # an earlier run's series
    procs = []
    deadline = time.monotonic() + timeout
    try:
        if node_exporter_url is None:
            ne_port = free_port()
            node_exporter_url = f"http://127.0.0.1:{ne_port}"
            # Only the textfile collector: the probe is about walkerd's file, and a node's own
            # figures would only slow the scrape.
            start("node_exporter", [NODE_EXPORTER, f"--web.listen-address=127.0.0.1:{ne_port}",
                                    "--collector.disable-defaults", "--collector.textfile",
                                    f"--collector.textfile.directory={textfile_dir}"], work, procs)
        target = urllib.parse.urlparse(node_exporter_url).netloc
        until("node_exporter's /metrics", lambda: get(f"{node_exporter_url}/metrics"), deadline,
              procs)
        prom_port = free_port()
        prometheus = f"http://127.0.0.1:{prom_port}"
        config = os.path.join(work, "prometheus.yml")
        with open(config, "w") as f:
            f.write("global:\n  scrape_interval: 1s\n  evaluation_interval: 1s\n")
            if rules:
                f.write(f"rule_files:\n  - {json.dumps(os.path.abspath(rules))}\n")
            f.write("scrape_configs:\n  - job_name: walker\n    static_configs:\n"
                    f"      - targets: [{json.dumps(target)}]\n")
        start("prometheus", [PROMETHEUS, f"--config.file={config}",
                             f"--storage.tsdb.path={os.path.join(work, 'tsdb')}",
                             f"--web.listen-address=127.0.0.1:{prom_port}"], work, procs)
        until("Prometheus to be ready", lambda: get(f"{prometheus}/-/ready"), deadline, procs)

        ours = f'{{job="walker", instance="{target}"}}'

        def modes():
            r = query(prometheus, "walkerd_mode" + ours)
            return r if len(r) == MODES else None
        series = until("walkerd_mode in Prometheus", modes, deadline, procs)
        current = [s["metric"]["mode"] for s in series if float(s["value"][1]) == 1.0]
        if len(current) != 1:
            raise ProbeFailure(f"walkerd_mode has {len(current)} series at 1: {series}")
        if expect_mode is not None and current[0] != expect_mode:
            raise ProbeFailure(f'walkerd_mode{{mode="{current[0]}"}} is 1, not mode {expect_mode}')
        overruns = until("walkerd_loop_overruns_total in Prometheus",
                         lambda: query(prometheus, "walkerd_loop_overruns_total" + ours), deadline,
                         procs)
        if len(overruns) != 1:
            raise ProbeFailure(f"walkerd_loop_overruns_total: {len(overruns)} series: {overruns}")
        line = (f'walkerd_mode{{mode="{current[0]}"}} 1 ({len(series)} modes), '
                f"walkerd_loop_overruns_total {overruns[0]['value'][1]}")
        if rules:
            def evaluated():
                groups = json.loads(get(f"{prometheus}/api/v1/rules"))["data"]["groups"]
                got = [r for g in groups for r in g["rules"]]
                bad = [f"{r['name']}: {r.get('lastError')}" for r in got if r["health"] == "err"]
                if bad:
                    raise ProbeFailure(f"alert rules fail to evaluate: {'; '.join(bad)}")
                return got if got and all(r["health"] == "ok" for r in got) else None
            got = until("the alert rules to evaluate", evaluated, deadline, procs)
            firing = sorted({r["name"] for r in got if r.get("state") == "firing"})
            line += f"; {len(got)} alert rules healthy, firing: {', '.join(firing) or 'none'}"
        if scrape_out:
            with open(scrape_out, "w") as f:
                f.write(get(f"{node_exporter_url}/metrics"))
        return True, f"PASS: Prometheus {prometheus} scraping {node_exporter_url}: {line}"
    except ProbeFailure as e:
        return False, f"FAIL: {e}"
    finally:
        stop(procs)
        if own_work:
            shutil.rmtree(work, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--textfile-dir", default="/var/lib/prometheus/node-exporter")
    ap.add_argument("--rules", help="alert rules to load (walkerd.rules.yml)")
    ap.add_argument("--expect-mode", help="the mode walkerd_mode must say (idle, track, ...)")
    ap.add_argument("--node-exporter-url", help="a running node_exporter instead of our own")
    ap.add_argument("--scrape-out", help="save node_exporter's /metrics here")
    ap.add_argument("--work", help="scratch folder (default: a temporary one, removed)")
    ap.add_argument("--timeout", type=float, default=90.0)
    a = ap.parse_args()
    needed = [PROMETHEUS] + ([] if a.node_exporter_url else [NODE_EXPORTER])
    missing = [p for p in needed if shutil.which(p) is None]
    if missing:
        print(f"SKIPPED: {', '.join(missing)} not installed (Debian packages prometheus, "
              "prometheus-node-exporter; tools/install-deps.sh)")
        return 77
    ok, line = probe(a.textfile_dir, a.work, a.rules, a.expect_mode, a.node_exporter_url,
                     a.scrape_out, a.timeout)
    print(line)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
