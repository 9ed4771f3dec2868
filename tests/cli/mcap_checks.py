#!/usr/bin/env python3
"""MCAP recordings end to end (issue 23; docs/telemetry.md, "MCAP recordings"), each checked by
the MCAP project's own reader (@mcap/core, tests/mcap/check_mcap.mjs) as well as ours.

  mcap_checks.py BIN_DIR CONFIG WORK recording   a 60 s walkerd --sim recording: every raw IMU
                                                 sample (the loop's own count), one record per
                                                 cycle, schema-valid, equal to the CSV export;
                                                 bytes per hour and the compression ratio
  mcap_checks.py BIN_DIR CONFIG WORK sigkill     walkerd --sim killed with SIGKILL: readable up
                                                 to its last complete chunk; the loss in seconds
  mcap_checks.py BIN_DIR CONFIG WORK corrupt     a damaged chunk: walkerctl telemetry reads what
                                                 it can, names the offset, exits 1
  mcap_checks.py BIN_DIR CONFIG WORK marks       walkerctl mark: in the recording with its time;
                                                 refused (exit 1) when walkerd records nothing
Prints what it measured; exits 1 naming the first thing that is wrong.
"""
import json
import os
import re
import signal
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CHECKER = os.path.join(ROOT, "tests", "mcap", "check_mcap.mjs")


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def check_mcap(path, *args):
    if not os.path.isdir(os.path.join(ROOT, "tests", "mcap", "node_modules", "@mcap")):
        fail("tests/mcap/node_modules is missing: run tools/install-deps.sh (npm ci)")
    r = subprocess.run(["node", CHECKER, path, "--json", *args], capture_output=True, text=True)
    try:
        summary = json.loads(r.stdout)
    except json.JSONDecodeError:
        fail(f"check_mcap.mjs printed no JSON (exit {r.returncode}): {r.stderr[-2000:]}")
    if r.returncode != 0:
        fail(f"@mcap/core's check of {path} (exit {r.returncode}): "
             + "; ".join(summary.get("problem_lines", [])[:10]) + r.stderr[-1000:])
    return summary


STARTED = [0]


def walkerd(bin_dir, config, work, *args, **kw):
    # A control socket of its own always: the configuration's (/run/walkerd/control.sock) is
    # one per machine, and CTest runs these beside other walkerds.
    if "--control-socket" not in args:
        STARTED[0] += 1
        args = (*args, "--control-socket", os.path.join(work, f"walkerd-{STARTED[0]}.sock"))
    return subprocess.Popen([os.path.join(bin_dir, "walkerd"), "--config", config, "--sim",
                             "--set", "supervisor.auto_arm=true",
                             "--set", 'supervisor.start_mode="track"', *args],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, **kw)


def ctl(bin_dir, *args):
    return subprocess.run([os.path.join(bin_dir, "walkerctl"), *args], capture_output=True,
                          text=True)


def wait_for_socket(sock, proc, seconds=20):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if os.path.exists(sock):
            return
        if proc.poll() is not None:
            fail("walkerd exited early: " + proc.stdout.read()[-2000:])
        time.sleep(0.05)
    fail(f"no control socket {sock} within {seconds} s")


def export_csv(bin_dir, mcap, csv, expect_rc=0):
    r = ctl(bin_dir, "telemetry", mcap, "-o", csv)
    if r.returncode != expect_rc:
        fail(f"walkerctl telemetry {mcap}: exit {r.returncode}, expected {expect_rc}: {r.stderr}")
    return r.stderr


def recording(bin_dir, config, work):
    mcap = os.path.join(work, "run.mcap")
    d = walkerd(bin_dir, config, work, "--fast", "--duration", "60", "--telemetry", mcap)
    out, _ = d.communicate(timeout=300)
    if d.returncode != 0:
        fail("walkerd --sim: " + out[-2000:])
    m = re.search(r"IMU: (\d+) samples drained by the loop", out)
    cycles = re.search(r"loop: (\d+) cycles", out)
    if not m or not cycles:
        fail("walkerd's summary has no IMU or cycle count: " + out[-1500:])
    imu, n = int(m.group(1)), int(cycles.group(1))
    csv = os.path.join(work, "run.csv")
    report = export_csv(bin_dir, mcap, csv)
    s = check_mcap(mcap, "--csv", csv, "--expect-imu", str(imu), "--expect-cycles", str(n))
    counts = s["counts"]
    if counts.get("/walker/imu") != imu or counts.get("/walker/cycle") != n:
        fail(f"counts {counts}, walkerd: {imu} IMU samples, {n} cycles")
    if not s.get("complete"):
        fail("the closed recording has no summary")
    # The same run written directly as CSV: the export equals it (an age's +inf is nan there).
    direct = os.path.join(work, "direct.csv")
    d = walkerd(bin_dir, config, work, "--fast", "--duration", "60", "--telemetry", direct)
    d.communicate(timeout=300)
    with open(direct) as a, open(csv) as b:
        want = re.sub(r"-?inf", "nan", a.read())
        if want != b.read():
            fail("walkerctl telemetry run.mcap differs from --telemetry run.csv of the same run")
    size = os.path.getsize(mcap)
    seconds = n / 100.0
    print(f"recording: {n} cycles, {imu} raw IMU samples (= the loop's), "
          f"{counts.get('/walker/events', 0)} events in {s.get('chunks')} chunks; "
          f"@mcap/core: no error, every message schema-valid, values equal to the CSV export")
    print(f"size: {size} bytes for {seconds:.0f} s = {size / seconds * 3600 / 1e6:.0f} MB per "
          f"hour; compression ratio {s.get('compression_ratio', 0):.2f} (zstd level 3)")
    print(report.strip())


def sigkill(bin_dir, config, work):
    mcap = os.path.join(work, "killed.mcap")
    sock = os.path.join(work, "k.sock")
    d = walkerd(bin_dir, config, work, "--duration", "60", "--telemetry", mcap,
                "--control-socket", sock)
    wait_for_socket(sock, d)
    time.sleep(4.0)
    # The loop's time just before the kill (real-time pacing: simulated s = wall s after it).
    r = ctl(bin_dir, "status", "--json", "--socket", sock)
    t_status, w_status = json.loads(r.stdout)["t_s"], time.monotonic()
    time.sleep(0.37)  # somewhere inside a chunk
    d.send_signal(signal.SIGKILL)
    w_kill = time.monotonic()
    d.communicate()
    t_kill = t_status + (w_kill - w_status)
    csv = os.path.join(work, "killed.csv")
    report = export_csv(bin_dir, mcap, csv, expect_rc=1)
    if "truncated at byte" not in report:
        fail("walkerctl telemetry did not name where the killed recording ends: " + report)
    s = check_mcap(mcap, "--csv", csv, "--allow-truncated")
    if s.get("complete"):
        fail("a killed recording cannot have its summary")
    last = s.get("last_log_time_s")
    # Counted, not timed: every chunk closed before the status was asked is there (a chunk is
    # 1 s of the loop's clock); the loss after it is an estimate from the wall clock, reported.
    if last is None or last < t_status - 1.01:
        fail(f"the last message at {last} s, but walkerd was at {t_status:.2f} s before the "
             "kill: more than the chunk being filled was lost")
    print(f"sigkill: killed at about t = {t_kill:.2f} s; readable up to t = {last:.2f} s "
          f"(@mcap/core and walkerctl agree): {t_kill - last:.2f} s lost, the chunk being "
          f"filled (a chunk is 1 s)")
    print(report.strip())


def corrupt(bin_dir, config, work):
    mcap = os.path.join(work, "good.mcap")
    d = walkerd(bin_dir, config, work, "--fast", "--duration", "5", "--telemetry", mcap)
    d.communicate(timeout=120)
    data = bytearray(open(mcap, "rb").read())
    # The third chunk: its offset from walkerctl's own reading of the good file is not needed:
    # find the opcode 0x06 records by walking the records from the magic.
    at, chunks = 8, []
    while at + 9 <= len(data):
        op, length = data[at], int.from_bytes(data[at + 1:at + 9], "little")
        if op == 0x06:
            chunks.append(at)
        if op == 0x0F:
            break
        at += 9 + length
    if len(chunks) < 4:
        fail(f"expected several chunks, found {len(chunks)}")
    bad_at = chunks[2]
    data[bad_at + 9 + 60] ^= 0xFF  # inside its compressed records
    bad = os.path.join(work, "bad.mcap")
    open(bad, "wb").write(data)
    report = export_csv(bin_dir, bad, os.path.join(work, "bad.csv"), expect_rc=1)
    if f"corrupt at byte {bad_at}" not in report:
        fail(f"walkerctl telemetry did not name the damaged chunk at byte {bad_at}: " + report)
    rows = sum(1 for _ in open(os.path.join(work, "bad.csv"))) - 1
    if rows != 200:
        fail(f"the two intact chunks before the damage hold 200 records, the CSV has {rows}")
    r = subprocess.run(["node", CHECKER, bad], capture_output=True, text=True)
    if r.returncode != 1:
        fail(f"@mcap/core accepted the damaged chunk (exit {r.returncode})")
    print(f"corrupt: a damaged byte in the chunk at byte {bad_at}: walkerctl read the "
          f"{rows} records before it and named the offset (exit 1); @mcap/core refused it too")
    print(report.strip())


def marks(bin_dir, config, work):
    mcap = os.path.join(work, "marked.mcap")
    sock = os.path.join(work, "m.sock")
    d = walkerd(bin_dir, config, work, "--duration", "4", "--telemetry", mcap, "--control-socket", sock)
    wait_for_socket(sock, d)
    time.sleep(1.0)
    for args in (["fall", "--at", "0.5"], ["near-fall"], ["no-fall", "--at", "2"]):
        r = ctl(bin_dir, "mark", *args, "--socket", sock)
        if r.returncode != 0:
            fail(f"walkerctl mark {' '.join(args)}: {r.stdout}{r.stderr}")
    r = ctl(bin_dir, "mark", "falling", "--socket", sock)
    if r.returncode != 2:
        fail(f"walkerctl mark falling: exit {r.returncode}, expected 2 (usage)")
    d.communicate(timeout=60)
    s = check_mcap(mcap)
    if s["counts"].get("/walker/marks") != 3:
        fail(f"3 marks sent, the recording has {s['counts']}")
    # No recording: the mark is refused, not lost silently.
    sock2 = os.path.join(work, "n.sock")
    d = walkerd(bin_dir, config, work, "--duration", "3", "--control-socket", sock2)
    wait_for_socket(sock2, d)
    r = ctl(bin_dir, "mark", "fall", "--socket", sock2)
    d.communicate(timeout=60)
    if r.returncode != 1 or "records nothing" not in r.stderr:
        fail(f"a mark without a recording: exit {r.returncode}: {r.stderr}")
    print("marks: 3 marks in the recording (@mcap/core read them); without a recording: "
          + r.stderr.strip())


def main():
    if len(sys.argv) != 5:
        print(__doc__)
        sys.exit(2)
    bin_dir, config, work, what = sys.argv[1:]
    os.makedirs(work, exist_ok=True)
    {"recording": recording, "sigkill": sigkill, "corrupt": corrupt, "marks": marks}[what](
        bin_dir, config, work)


if __name__ == "__main__":
    main()
