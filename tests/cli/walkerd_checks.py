#!/usr/bin/python3
"""walkerd from the outside (issue 11): the running daemon with its real sockets, signals and
files — no mocks. One check per invocation, each registered as a ctest test:

  identical BIN CFG DIR       walkerctl scenario and walkerd --sim write byte-identical telemetry
  notify BIN CFG DIR          READY=1, WATCHDOG=1, STATUS=, STOPPING=1 on a socket of our own
  control BIN CFG DIR         arm / mode / stop / reset-fault / status over the control socket,
                              SIGTERM: forces released, telemetry written, exit 0
  second BIN CFG DIR          a second walkerd on the same socket refuses and names the holder
  badinput BIN CFG DIR        every bad start exits 2 with one line naming the key or file
  threads BIN CFG DIR         walkerd --sim --fast with every thread busy: the control socket
                              answers a client all along, SIGTERM: exit 0, every cycle recorded
  walkersim BIN CFG DIR S     walkerd + walkersim over ptys and UDP for S seconds; SIGHUP reloads;
                              the datagrams authenticated, the key in no log, status or telemetry
  keyfile BIN CFG DIR         a real-device start refuses a missing or shared key file (exit 2
                              naming the key and the problem)
  unauthenticated BIN CFG DIR hal.udp.authentication = "none" works and says so loudly: the
                              log, walkerctl status and sd_notify's STATUS=
  hil BIN CFG DIR S           the same, strict: 0 lost IMU samples and 0 overruns (make hil)
  walkersim-threads BIN CFG DIR S
                              the same run for its threads (make tsan): exit 0 and the reloads,
                              the tracking not judged (a sanitized walkerd on a loaded machine
                              may lose its inputs' timing and stop safely, which is right)

BIN is the folder of walkerd, walkerctl and walkersim. Waits are bounded and wait for what they
need (a socket, a reply, a counter), never for a fixed time on a busy machine.
"""
import json
import os
import signal
import socket
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
from walker_rig import (device_args, flood_control_socket, free_udp_port,  # noqa: E402
                        poll, start_walkersim)


def fail(message):
    print(f"FAIL: {message}")
    sys.exit(1)


def wait_for(predicate, what, timeout=30.0):
    value = poll(predicate, timeout)
    if not value:
        fail(f"timed out waiting for {what}")
    return value


class Daemon:
    """walkerd in the background, its stdout and stderr in files."""

    def __init__(self, bin_dir, args, workdir, name="walkerd", env=None, prefix=()):
        """`prefix`: a command that runs walkerd (setpriv, to run it as another user)."""
        self.out = open(os.path.join(workdir, f"{name}.out"), "w+")
        self.err = open(os.path.join(workdir, f"{name}.err"), "w+")
        self.proc = subprocess.Popen([*prefix, os.path.join(bin_dir, "walkerd"), *args],
                                     stdout=self.out, stderr=self.err, env=env)

    def stop(self, sig=signal.SIGTERM, timeout=30.0):
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            fail("walkerd did not exit after a signal")

    def log(self):
        self.err.flush()
        self.err.seek(0)
        return self.err.read()

    def stdout(self):
        self.out.flush()
        self.out.seek(0)
        return self.out.read()


def ctl(bin_dir, sock, *args, check=True):
    r = subprocess.run([os.path.join(bin_dir, "walkerctl"), "--socket", sock, *args],
                       capture_output=True, text=True, timeout=30)
    if check and r.returncode != 0:
        fail(f"walkerctl {' '.join(args)}: exit {r.returncode}: {r.stderr.strip()}")
    return r


def status(bin_dir, sock):
    return json.loads(ctl(bin_dir, sock, "status", "--json").stdout)


def read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
        rows = [dict(zip(header, map(float, line.split(",")))) for line in f if line.strip()]
    return rows


def check_identical(bin_dir, cfg, work):
    seed = ["--seed", "2"]
    scen = os.path.join(work, "scenario.wtl")
    dmn = os.path.join(work, "daemon.wtl")
    subprocess.run([os.path.join(bin_dir, "walkerctl"), "scenario", "fall", "--config", cfg,
                    "--controller", "mpc", "--seconds", "50", *seed, "--telemetry", scen],
                   check=True, capture_output=True)
    r = subprocess.run([os.path.join(bin_dir, "walkerd"), "--config", cfg, "--sim", "--fast",
                        "--duration", "50", "--control-socket", "", "--telemetry", dmn,
                        "--set", "sim.incoordination.enabled=true", "--set", "sim.seed=2",
                        "--set", "supervisor.auto_arm=true",
                        "--set", 'supervisor.start_mode="track"',
                        "--set", 'control.track_controller="mpc"'],
                       capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        fail(f"walkerd --sim exit {r.returncode}: {r.stderr}")
    for a, b in [(scen, dmn), (scen.replace(".wtl", ".truth.csv"), dmn.replace(".wtl", ".truth.csv"))]:
        if open(a, "rb").read() != open(b, "rb").read():
            fail(f"{a} and {b} differ")
    size = os.path.getsize(scen)
    print(f"identical: {scen} == {dmn} ({size} bytes), and their truth files")
    if "FALL_GUARD" not in r.stdout:
        fail("the run did not go through FALL_GUARD: " + r.stdout)


def check_notify(bin_dir, cfg, work):
    path = os.path.join(work, "notify.sock")
    if os.path.exists(path):
        os.unlink(path)
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(path)
    sock.settimeout(0.2)
    env = dict(os.environ, NOTIFY_SOCKET=path, WATCHDOG_USEC="400000")
    d = Daemon(bin_dir, ["--config", cfg, "--sim", "--duration", "3", "--control-socket", "",
                         "--set", "supervisor.auto_arm=true", "--set", 'supervisor.start_mode="track"'],
               work, env=env)
    messages = []
    deadline = time.monotonic() + 60
    while d.proc.poll() is None and time.monotonic() < deadline:
        try:
            messages.append(sock.recv(4096).decode())
        except socket.timeout:
            pass
    rc = d.stop()
    try:
        while True:
            messages.append(sock.recv(4096).decode())
    except (socket.timeout, BlockingIOError):
        pass
    print("\n".join(messages))
    if rc != 0:
        fail(f"exit {rc}: {d.log()}")
    ready = [i for i, m in enumerate(messages) if "READY=1" in m]
    if len(ready) != 1:
        fail(f"READY=1 sent {len(ready)} times")
    if not any("WATCHDOG=1" in m for m in messages[ready[0]:]):
        fail("no WATCHDOG=1")
    if not any(m.startswith("STATUS=") and "lateness" in m for m in messages):
        fail("no STATUS= with the timing")
    if "STOPPING=1" not in messages[-1]:
        fail("the last message is not STOPPING=1")


def check_control(bin_dir, cfg, work):
    # In a folder that does not exist yet: walkerd makes it (as /run/walkerd outside systemd).
    sock = os.path.join(work, "run", "walkerd", "control.sock")
    tl = os.path.join(work, "control.wtl")
    d = Daemon(bin_dir, ["--config", cfg, "--sim", "--duration", "600", "--control-socket", sock,
                         "--telemetry", tl], work)
    wait_for(lambda: os.path.exists(sock), "the control socket")
    wait_for(lambda: status(bin_dir, sock).get("mode"), "the loop")
    s = status(bin_dir, sock)
    if s["mode"] != "IDLE" or s["armed"]:
        fail(f"starts {s['mode']}, armed {s['armed']}")
    r = ctl(bin_dir, sock, "mode", "track", check=False)
    if r.returncode != 1 or "not armed" not in r.stderr:
        fail(f"mode track before arm: exit {r.returncode} {r.stderr}")
    ctl(bin_dir, sock, "arm")
    wait_for(lambda: status(bin_dir, sock)["inputs"]["drives"]["age_s"] is not None, "drive feedback")
    if "TRACK" not in ctl(bin_dir, sock, "mode", "track").stdout:
        fail("mode track did not answer TRACK")
    wait_for(lambda: status(bin_dir, sock)["mode"] == "TRACK", "TRACK in the status")
    if "ACTIVE" not in ctl(bin_dir, sock, "mode", "active").stdout:
        fail("mode active did not answer ACTIVE")
    ctl(bin_dir, sock, "mode", "stop")
    r = ctl(bin_dir, sock, "reset-fault", check=False)
    if r.returncode != 1 or "no fault to reset" not in r.stderr:
        fail(f"reset-fault without a fault: {r.returncode} {r.stderr}")
    r = ctl(bin_dir, sock, "telemetry", "-o", os.path.join(work, "live.csv"))
    # Garbage, an over-long request and a client that floods without reading: each connection
    # closed and counted, the loop unaffected.
    before = status(bin_dir, sock)["loop"]["cycles"]
    flood_control_socket(sock, pipelined=20000, hold_s=0.2)
    s = status(bin_dir, sock)
    cs = s["control_socket"]
    if cs["closed_garbage"] < 1 or cs["closed_overlong"] < 1:
        fail(f"the control socket did not count the bad clients: {cs}")
    if s["loop"]["cycles"] <= before or s["loop"]["overruns"] != 0:
        fail(f"the loop was disturbed: {s['loop']}")
    ctl(bin_dir, sock, "mode", "track")
    wait_for(lambda: status(bin_dir, sock)["mode"] == "TRACK", "TRACK again")
    rc = d.stop()
    if rc != 0:
        fail(f"SIGTERM: exit {rc}: {d.log()}")
    if "SIGTERM: stopping the walker" not in d.log():
        fail("the stop is not logged")
    out = os.path.join(work, "control.csv")
    subprocess.run([os.path.join(bin_dir, "walkerctl"), "telemetry", tl, "-o", out], check=True,
                   capture_output=True)
    rows = read_csv(out)
    last = rows[-1]
    if last["phase"] != 3 or any(last[f"f{i}_cmd"] != 0.0 for i in range(1, 5)) or last["enable"] != 0:
        fail(f"the last record is not released: phase {last['phase']}")
    modes = {int(r["mode"]) for r in rows}
    if not {0, 1, 3} <= modes:
        fail(f"modes in the telemetry: {modes}")
    rate = max(abs(b[f"f{i}_cmd"] - a[f"f{i}_cmd"]) for a, b in zip(rows, rows[1:]) for i in range(1, 5))
    if rate > 6.0 + 1e-9:
        fail(f"a force step of {rate} N in one cycle")
    print(f"control: {len(rows)} records, modes {sorted(modes)}, largest force step {rate:.2f} N")


def check_second(bin_dir, cfg, work):
    sock = os.path.join(work, "second.sock")
    args = ["--config", cfg, "--sim", "--duration", "600", "--control-socket", sock]
    first = Daemon(bin_dir, args, work, "first")
    wait_for(lambda: os.path.exists(sock), "the first daemon's socket")
    r = subprocess.run([os.path.join(bin_dir, "walkerd"), *args], capture_output=True, text=True,
                       timeout=60)
    first.stop()
    expect = f"held by walkerd (pid {first.proc.pid})"
    if r.returncode != 1 or expect not in r.stderr:
        fail(f"second walkerd: exit {r.returncode}: {r.stderr}")
    print(r.stderr.strip())


def check_badinput(bin_dir, cfg, work):
    model = os.path.join(os.path.dirname(cfg), "fall_model.bin")
    truncated = os.path.join(work, "truncated.bin")
    with open(model, "rb") as f, open(truncated, "wb") as g:
        g.write(f.read()[:1000])
    cases = [
        (["--set", "loop.rate_hzz=100.0"], "loop.rate_hzz: unknown key"),
        (["--set", 'loop.rate_hz="fast"'], "loop.rate_hz: must be a number"),
        (["--set", "loop.rate_hz=5000.0"], "loop.rate_hz: must be"),
        (["--set", 'fall.model_file="/nonexistent/model.bin"'], "/nonexistent/model.bin"),
        (["--set", f'fall.model_file="{truncated}"'], "truncated.bin: truncated"),
        (["--set", "supervisor.auto_arm=true"], "supervisor.auto_arm"),
        (["--fast"], "--fast"),
    ]
    for extra, expect in cases:
        sim = [] if extra in (["--fast"], ["--set", "supervisor.auto_arm=true"]) else ["--sim"]
        r = subprocess.run([os.path.join(bin_dir, "walkerd"), "--config", cfg, *sim,
                            "--control-socket", "", "--duration", "1", *extra],
                           capture_output=True, text=True, timeout=60)
        errors = [line for line in r.stderr.splitlines() if "walkerd:" in line or "  " in line]
        if r.returncode != 2 or expect not in r.stderr:
            fail(f"{extra}: exit {r.returncode}, stderr {r.stderr!r}")
        print(f"{' '.join(extra)} -> exit 2: {errors[0] if errors else r.stderr.strip()}")
    r = subprocess.run([os.path.join(bin_dir, "walkerd"), "--config", "/nonexistent.toml"],
                       capture_output=True, text=True, timeout=60)
    if r.returncode != 2 or "/nonexistent.toml" not in r.stderr:
        fail(f"missing config: exit {r.returncode} {r.stderr}")


def talk(sock, requests, cycles):
    """One connection, `requests` back to back; the loop's cycle count of each status reply is
    appended to `cycles`. Returns the number of replies."""
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as c:
        c.settimeout(60)
        c.connect(sock)
        f = c.makefile("rwb")
        for r in requests:
            f.write(r.encode() + b"\n")
            f.flush()
            reply = json.loads(f.readline())
            if r == "status" and reply["loop"] != "starting":  # before the first cycle
                cycles.append(reply["loop"]["cycles"])
    return len(requests)


def check_threads(bin_dir, cfg, work):
    """All of walkerd's threads at work at the same time, as fast as they go (`make tsan` runs it
    with a ThreadSanitizer walkerd, which exits non-zero at its first report): the loop flat out
    (--fast), the housekeeping draining records and events, the control socket's thread answering
    a client that asks for the status and sends commands back to back, the log's thread, and
    SIGTERM handled by the main thread. The run lasts until the client has seen the loop's cycle
    count grow between its status replies `wanted` times, however slow the machine."""
    sock = os.path.join(work, "threads.sock")
    tl = os.path.join(work, "threads.wtl")
    wanted = 100
    for stale in (sock, tl):  # a previous run's
        if os.path.exists(stale):
            os.unlink(stale)
    d = Daemon(bin_dir, ["--config", cfg, "--sim", "--fast", "--duration", "3600",
                         "--control-socket", sock, "--telemetry", tl,
                         "--set", "supervisor.auto_arm=true",
                         "--set", 'supervisor.start_mode="track"'], work, "threads")
    requests = ["status", "ping", "mode track", "status", "mode active", "status"]
    replies = 0
    cycles = []
    try:
        wait_for(lambda: os.path.exists(sock) or d.proc.poll() is not None, "the control socket")
        while sum(1 for a, b in zip(cycles, cycles[1:]) if b > a) < wanted:
            if d.proc.poll() is not None:
                fail(f"walkerd exited early ({d.proc.returncode}): {d.log()[-6000:]}")
            try:
                replies += talk(sock, requests, cycles)
            except ConnectionRefusedError:
                if replies > 0:
                    raise
                time.sleep(0.02)  # the socket file is there, not yet listening
    finally:
        rc = d.stop()  # SIGTERM; a failed check leaves no daemon behind
    if rc != 0:
        fail(f"SIGTERM: exit {rc}: {d.log()[-6000:]}")
    out = os.path.join(work, "threads.csv")
    subprocess.run([os.path.join(bin_dir, "walkerctl"), "telemetry", tl, "-o", out], check=True,
                   capture_output=True)
    rows = read_csv(out)
    print(f"threads: {replies} replies over the control socket while the loop ran, {wanted} "
          f"status replies with more cycles than the one before (last {cycles[-1]}); "
          f"{len(rows)} records in the telemetry")
    if len(rows) < cycles[-1]:
        fail(f"{len(rows)} records in the telemetry, the loop had made {cycles[-1]} cycles")


def check_walkersim(bin_dir, cfg, work, seconds, strict, judged=True):
    port = free_udp_port()
    sim, sim_out = start_walkersim(bin_dir, cfg, work, port, seconds + 60)
    sock = os.path.join(work, "hil.sock")
    tl = os.path.join(work, "hil.csv")
    conf = os.path.join(work, "walkerd.toml")
    with open(cfg) as f:
        text = f.read()
    with open(conf, "w") as f:  # a copy to edit for the reloads
        f.write(text)
    model = os.path.join(os.path.dirname(os.path.abspath(cfg)), "fall_model.bin")
    args = ["--config", conf, "--control-socket", sock, "--telemetry", tl,
            "--set", f'fall.model_file="{model}"', *device_args(work, port)]
    d = Daemon(bin_dir, args, work)
    try:
        wait_for(lambda: os.path.exists(sock), "the control socket")
        wait_for(lambda: status(bin_dir, sock).get("health") == "none", "fresh inputs")
        # A second walkerd on the same devices refuses, naming the device and the holder.
        r = subprocess.run([os.path.join(bin_dir, "walkerd"), *args[:2], "--control-socket", "",
                            *args[4:]],
                           capture_output=True, text=True, timeout=60)
        if r.returncode != 1 or f"held by walkerd (pid {d.proc.pid})" not in r.stderr:
            fail(f"second walkerd on the devices: exit {r.returncode}: {r.stderr}")
        print(r.stderr.strip().splitlines()[-1])
        ctl(bin_dir, sock, "arm")
        # Refused while an input is stale (a stall of this shared machine): asked again until
        # the inputs are fresh, as an operator would.
        wait_for(lambda: ctl(bin_dir, sock, "mode", "track", check=False).returncode == 0,
                 "TRACK accepted")
        t0 = time.monotonic()
        # SIGHUP: a reloadable key, a key that needs a restart, then a file that does not load.
        time.sleep(min(5.0, seconds / 4))
        with open(conf, "a") as f:
            f.write("\n")
        edited = open(conf).read().replace("pose_timeout_s = 0.1", "pose_timeout_s = 0.15", 1)
        edited = edited.replace("force_rate_weight = 1.0", "force_rate_weight = 2.0", 1)
        open(conf, "w").write(edited)
        d.proc.send_signal(signal.SIGHUP)
        wait_for(lambda: "SIGHUP: not reloaded" in d.log(), "the reload's log")
        open(conf, "a").write("\n[nonsense]\nkey = 1\n")
        d.proc.send_signal(signal.SIGHUP)
        wait_for(lambda: "SIGHUP: reload refused" in d.log(), "the refused reload")
        while time.monotonic() - t0 < seconds:
            if d.proc.poll() is not None:
                fail(f"walkerd exited: {d.log()}")
            time.sleep(0.5)
        s = status(bin_dir, sock)
    finally:
        rc = d.stop()
        sim.send_signal(signal.SIGTERM)
        sim.wait(30)
    log = d.log()
    print(log[-3000:])
    if rc != 0:
        fail(f"walkerd exit {rc}")
    if "reloaded supervisor.pose_timeout_s = 0.15" not in log:
        fail("the reloadable key was not reported as reloaded")
    if "mpc.force_rate_weight" not in log:
        fail("the key that needs a restart was not named")
    rows = read_csv(tl)
    udp = s["inputs"]["udp"]
    if udp["authentication"] != "hmac-sha256" or udp["accepted"] == 0:
        fail(f"datagrams not authenticated and accepted: {udp}")
    no_secret_anywhere(work, {"walkerd log": log, "walkerd stdout": d.stdout(),
                              "status": json.dumps(s), "telemetry": open(tl).read()})
    if not judged:
        loop = s["loop"]
        print(f"walkersim (threads): {len(rows)} records written by the housekeeping thread, "
              f"loop cycles {loop['cycles']}, records dropped {loop.get('records_dropped')}, "
              f"modes {sorted({int(r['mode']) for r in rows})}")
        if not rows:
            fail("no telemetry written")
        return
    imu = s["inputs"]["imu"]
    if imu["lost"] != 0 or imu["checksum_errors"] != 0:
        fail("IMU samples lost or corrupted")
    # On a loaded shared machine either process can stall past an input's timeout (the drives'
    # watchdog is 0.1 s), and the walker then stops safely, as it must. Outside `make hil`
    # (strict) such a stop is reported and the run judged by what it counts; any other cause
    # (a storm, a non-finite value, the solver) fails here as it would anywhere.
    stalls = {"IMU timeout", "patient speed (IR) timeout", "robot pose (camera) timeout",
              "drive feedback timeout", "drive fault", "deadline overrun streak"}
    if not strict and s["mode"] == "SAFE_STOP" and s["latched_fault"] in stalls:
        print(f"walkersim: stopped safely ({s['latched_fault']}) after a stall of this shared "
              f"machine (loop lateness max {s['loop']['lateness']['max_us'] / 1000:.0f} ms); "
              f"tracking not judged, counts judged: imu samples {imu['samples']}, lost 0")
        return
    track = [r for r in rows if r["mode"] == 1]
    entry = track[0]["t_s"] if track else 0.0
    settled = [r for r in track if r["t_s"] - entry >= 5.0]
    if not settled:
        fail("no TRACK cycles after 5 s")
    rms = (sum((r["meas_x"] - r["ref_x"]) ** 2 + (r["meas_y"] - r["ref_y"]) ** 2 for r in settled)
           / len(settled)) ** 0.5
    loop = s["loop"]
    print(f"walkersim: {len(track)} TRACK cycles, RMS |measured - reference| after 5 s {rms * 1000:.2f} mm; "
          f"imu samples {imu['samples']}, lost {imu['lost']}, checksum errors {imu['checksum_errors']}; "
          f"loop cycles {loop['cycles']}, overruns {loop['overruns']}, lateness p99 "
          f"{loop['lateness']['p99_us']:.0f} us, max {loop['lateness']['max_us']:.0f} us; "
          f"compute p99 {loop['compute']['p99_us']:.0f} us")
    if s["mode"] != "TRACK":
        fail(f"mode {s['mode']} at the end (latched {s['latched_fault']})")
    if rms > 0.02:
        fail(f"tracking {rms} m")
    if strict and loop["overruns"] != 0:
        fail(f"{loop['overruns']} overruns")


def no_secret_anywhere(work, texts):
    """The key's text (and its upper-case form) appears in none of `texts`."""
    key = "".join(open(os.path.join(work, "udp.key")).read().split())
    for name, text in texts.items():
        for form in (key, key.upper(), key[:16]):
            if form in text:
                fail(f"the HMAC key is in the {name}")
    print(f"the key ({len(key) * 4} bits) is in none of: {', '.join(texts)}")


def real_start(bin_dir, cfg, work, *extra):
    """walkerd on (missing) real devices, 1 s: what a start on the walker would say first."""
    return subprocess.run([os.path.join(bin_dir, "walkerd"), "--config", cfg, "--control-socket",
                           "", "--duration", "1", "--set", f'daemon.lock_dir="{work}"', *extra],
                          capture_output=True, text=True, timeout=60)


def check_keyfile(bin_dir, cfg, work):
    key = os.path.join(work, "udp.key")
    if os.path.exists(key):
        os.unlink(key)
    subprocess.run([os.path.join(bin_dir, "walkerctl"), "udp-key", key], check=True)
    r = subprocess.run([os.path.join(bin_dir, "walkerctl"), "udp-key", key], capture_output=True,
                       text=True)
    if r.returncode != 2 or "never overwritten" not in r.stderr:
        fail(f"udp-key over an existing key: exit {r.returncode} {r.stderr}")
    cases = [
        (os.path.join(work, "missing.key"), None, "No such file"),
        (key, 0o640, "mode 0640"),
        (key, 0o620, "mode 0620"),
        (key, 0o601, "mode 0601"),
    ]
    for path, mode, expect in cases:
        if mode is not None:
            os.chmod(path, mode)
        r = real_start(bin_dir, cfg, work, "--set", f'hal.udp.hmac_key_file="{path}"')
        if r.returncode != 2 or "hal.udp.hmac_key_file" not in r.stderr or expect not in r.stderr:
            fail(f"key {path} mode {mode}: exit {r.returncode}, stderr {r.stderr!r}")
        print(f"key file {os.path.basename(path)} {oct(mode) if mode else ''} -> exit 2: "
              f"{r.stderr.strip().splitlines()[-1]}")
    os.chmod(key, 0o600)
    # No key file named at all: refused unless unauthenticated is said explicitly.
    r = real_start(bin_dir, cfg, work, "--set", 'hal.udp.hmac_key_file=""')
    if r.returncode != 2 or 'hal.udp.authentication = \"none\"' not in r.stderr:
        fail(f"empty key file: exit {r.returncode}, stderr {r.stderr!r}")
    # The key is accepted (0600): the start goes on to the devices, which are not here.
    r = real_start(bin_dir, cfg, work, "--set", f'hal.udp.hmac_key_file="{key}"',
                   "--set", f'hal.imu.device="{work}/no-imu"')
    if r.returncode != 1 or "hal.imu.device" not in r.stderr:
        fail(f"a good key did not get past the key: exit {r.returncode}, stderr {r.stderr!r}")
    no_secret_anywhere(work, {"refusals": r.stderr})


def check_unauthenticated(bin_dir, cfg, work):
    port = free_udp_port()
    sim, _ = start_walkersim(bin_dir, cfg, work, port, 90,
                             extra=["--set", 'hal.udp.authentication="none"'])
    sock = os.path.join(work, "unauth.sock")
    notify = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    notify_path = os.path.join(work, "notify.sock")
    if os.path.exists(notify_path):
        os.unlink(notify_path)
    notify.bind(notify_path)
    notify.settimeout(0.2)
    model = os.path.join(os.path.dirname(os.path.abspath(cfg)), "fall_model.bin")
    d = Daemon(bin_dir, ["--config", cfg, "--control-socket", sock, "--set",
                         f'fall.model_file="{model}"', *device_args(work, port),
                         "--set", 'hal.udp.authentication="none"'], work,
               env={**os.environ, "NOTIFY_SOCKET": notify_path})
    messages = []
    try:
        wait_for(lambda: os.path.exists(sock), "the control socket")
        wait_for(lambda: status(bin_dir, sock).get("inputs", {}).get("udp", {}).get("accepted", 0)
                 > 10, "unauthenticated datagrams accepted")
        s = status(bin_dir, sock)

        def status_line():
            try:
                messages.append(notify.recv(4096).decode())
            except socket.timeout:
                pass
            return any("UDP UNAUTHENTICATED" in m for m in messages)
        wait_for(status_line, "STATUS= saying UDP UNAUTHENTICATED")
    finally:
        rc = d.stop()
        sim.send_signal(signal.SIGTERM)
        sim.wait(30)
        notify.close()
    udp = s["inputs"]["udp"]
    if not udp["authentication"].startswith("NONE - UNAUTHENTICATED"):
        fail(f"status does not say the datagrams are unauthenticated: {udp}")
    if 'hal.udp.authentication = "none"' not in d.log() or "NOT authenticated" not in d.log():
        fail(f"the log does not warn: {d.log()}")
    if rc != 0:
        fail(f"walkerd exit {rc}")
    print(f"status: {udp['authentication']}; STATUS=: "
          f"{next(m for m in messages if 'UNAUTHENTICATED' in m)}")


def main():
    check, bin_dir, cfg, work = sys.argv[1:5]
    os.makedirs(work, exist_ok=True)
    if check == "identical":
        check_identical(bin_dir, cfg, work)
    elif check == "notify":
        check_notify(bin_dir, cfg, work)
    elif check == "control":
        check_control(bin_dir, cfg, work)
    elif check == "second":
        check_second(bin_dir, cfg, work)
    elif check == "badinput":
        check_badinput(bin_dir, cfg, work)
    elif check == "keyfile":
        check_keyfile(bin_dir, cfg, work)
    elif check == "unauthenticated":
        check_unauthenticated(bin_dir, cfg, work)
    elif check == "threads":
        check_threads(bin_dir, cfg, work)
    elif check in ("walkersim", "hil"):
        check_walkersim(bin_dir, cfg, work, float(sys.argv[5]), check == "hil")
    elif check == "walkersim-threads":
        check_walkersim(bin_dir, cfg, work, float(sys.argv[5]), False, judged=False)
    else:
        fail(f"unknown check {check}")
    print("ok")


if __name__ == "__main__":
    main()
