#!/usr/bin/python3
"""system_test.py BUILD_DIR SOURCE_DIR VERSION CPACK: the package booted under a real systemd.

As a new user would (issue 20): `make package`'s .deb, a Debian 12 root (tests/pkg/system_root.py:
debootstrap'ed once from the machine's Debian archive, cached outside the build tree), booted with
systemd-nspawn (tests/pkg/container.py), `apt-get install ./walkerd_*.deb` inside it, walkersim
inside as the hardware-in-the-loop peer (a transient unit, as root: its ptys root:dialout 0660 like
a USB adapter's), the shipped walkerd.service plus one drop-in that points walkerd at walkersim's
ptys. Then the service is driven as an operator would, each check one named line:

  package     apt-get installs it offline (Depends already in the root), user walkerd made
  start       systemctl start: active only after READY=1; STATUS= names the mode
  walkerctl   a member of group walkerd arms and tracks; another user is refused
  reload      a changed reloadable key applied, RELOADING=1 then READY=1; a bad file refused,
              the daemon runs on
  stop        systemctl stop in TRACK: walkersim's record shows the forces ramp to zero within
              the limits; exit 0, within TimeoutStopSec
  syscalls    every system call walkerd made under the unit (strace from the host, start to stop)
              is in the unit's SystemCallFilter=, and none was refused with EPERM
  sigsegv     SIGSEGV: restarted, in IDLE, disarmed, reconnected to walkersim
  watchdog    SIGSTOP: the watchdog kills it, it restarts and reconnects
  exit2       a configuration that exits 2: not restarted, the message in systemctl status
  journal     journald has the priorities (journalctl -p warning / -p err -u walkerd)
  security    systemd-analyze security walkerd on the running unit: exposure <= 2.0
  prometheus  node_exporter + Prometheus inside, walkerd_mode and walkerd_loop_overruns_total
              through the HTTP API (docs/metrics.md)
  walkersim   stopped: it cleared the exclusive flags of the two walkerd killed above

Exit 0 when every judged check passed, 1 otherwise, 77 (one `SKIPPED:` line saying why) without
root, systemd-nspawn, debootstrap (for a root not cached yet) or the Debian archive. Waits poll
for states with generous bounds; nothing is judged by how long it took, except what systemd itself
judges (TimeoutStopSec, WatchdogSec).
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import system_root  # noqa: E402
from container import Container  # noqa: E402

# The metrics (docs/metrics.md) are judged like every other check; WALKER_SYSTEM_TEST_PROMETHEUS=
# reported only reports them (a machine whose archive lacks Debian's prometheus, say).
PROMETHEUS_JUDGED = os.environ.get("WALKER_SYSTEM_TEST_PROMETHEUS", "judged") == "judged"

CONFIG = "/etc/walkerd/walkerd.toml"
PACKAGE_DIR = "/mnt/walkerd-package"
# walkersim's ptys, linked where the unit's ProtectSystem=strict, PrivateTmp=yes walkerd sees them.
SIM_DIR = "/run/walkersim"
RECORD = f"{SIM_DIR}/drives.csv"
DROP_IN = f"""[Service]
# walkersim's IMU and SLCAN ptys instead of /dev/ttyUSB0 and can0 (the system test, HIL).
ExecStart=
ExecStart=/usr/bin/walkerd --config {CONFIG} --set 'hal.imu.device="{SIM_DIR}/imu"' \\
  --set 'hal.can.transport="slcan"' --set 'hal.can.device="{SIM_DIR}/can"'
"""


class CheckFailed(Exception):
    pass


def skip(reason):
    print(f"SKIPPED: {reason}")
    sys.exit(77)


def poll(predicate, what, timeout=60.0, every=0.2):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(every)
    raise CheckFailed(f"timed out after {timeout:.0f} s waiting for {what}")


class SystemTest:
    def __init__(self, c, work):
        self.c = c
        self.work = work
        self.results = []

    # --- helpers ----------------------------------------------------------------------------
    def props(self, *names, unit="walkerd"):
        out = self.c.run("systemctl", "show", unit, "-p", ",".join(names)).stdout
        return dict(line.split("=", 1) for line in out.splitlines() if "=" in line)

    def cursor(self):
        out = self.c.run("journalctl", "-n", "0", "--show-cursor", "--no-pager").stdout
        return out.strip().split("cursor: ", 1)[1]

    def journal(self, cursor, *args):
        return self.c.run("journalctl", "--no-pager", "-o", "cat", "-u", "walkerd",
                          "--after-cursor", cursor, *args).stdout

    def ctl(self, *args, user="alice"):
        return self.c.run("walkerctl", *args, user=user, check=False)

    def status(self):
        r = self.ctl("status", "--json")
        try:
            return json.loads(r.stdout) if r.returncode == 0 else None
        except json.JSONDecodeError:
            return None

    def running_pid(self):
        p = self.props("ActiveState", "SubState", "MainPID")
        return int(p["MainPID"]) if (p["ActiveState"], p["SubState"]) == ("active",
                                                                         "running") else 0

    def connected(self, what):
        """walkerd answers with every input fresh: its IMU and drives over walkersim's ptys."""
        s = poll(lambda: (s := self.status()) and s.get("health") == "none" and "mode" in s and s,
                 f"{what}: walkerd with every input fresh (walkersim's IMU, drives, datagrams)")
        return s

    def track(self):
        """Armed and in TRACK, as an operator gets there. On this shared machine a stall of
        walkerd or walkersim longer than an input's timeout (the drives' is 0.1 s) stops the
        walker safely, as it must, and latches SAFE_STOP: the operator resets the fault and
        starts again; a command refused while an input is stale is asked again."""
        def step():
            s = self.status()
            if s is None or "mode" not in s:  # not answering yet, or before the loop's first cycle
                return None
            if s["mode"] == "TRACK":
                return s
            if s["mode"] == "SAFE_STOP" or s.get("latched_fault"):
                self.ctl("reset-fault")
            elif not s.get("armed"):
                self.ctl("arm")
            else:
                self.ctl("mode", "track")
            return None

        return poll(step, "armed and in TRACK (walkerctl reset-fault, arm, mode track)",
                    timeout=120, every=0.3)

    def start(self):
        self.c.run("systemctl", "reset-failed", "walkerd", check=False)  # the start limit
        self.c.run("systemctl", "start", "walkerd", timeout=90)
        return self.running_pid()

    def record_rows(self):
        lines = self.c.read(RECORD).splitlines()[1:]
        return [[float(x) for x in line.split(",")] for line in lines if line]

    def result(self, name, judged, fn):
        t0 = time.monotonic()
        try:
            detail = fn()
            verdict = "PASS"
        except (CheckFailed, RuntimeError, subprocess.TimeoutExpired, KeyError, ValueError) as e:
            detail = str(e)
            verdict = "FAIL" if judged else "FAIL (reported, not judged)"
        line = f"system-test: {name}: {verdict} — {detail} [{time.monotonic() - t0:.1f} s]"
        print(line, flush=True)
        self.results.append((name, verdict, judged))
        return verdict == "PASS"

    # --- set-up -----------------------------------------------------------------------------
    def install(self, deb):
        r = self.c.run("apt-get", "install", "-y", "-q", "--no-install-recommends",
                       f"{PACKAGE_DIR}/{deb}", timeout=300)
        if "1 newly installed" not in r.stdout:
            raise CheckFailed(f"apt-get installed more than walkerd (its Depends were not all "
                              f"in the root): {r.stdout[-800:]}")
        user = self.c.run("getent", "passwd", "walkerd").stdout.strip()
        return f"apt-get install {deb}: Depends resolved offline; user {user}"

    def set_up_hil(self):
        c = self.c
        # Operators: alice may move the walker (group walkerd), bob is another user.
        c.run("useradd", "--create-home", "--groups", "walkerd", "alice")
        c.run("useradd", "--create-home", "bob")
        # systemd's debug log shows the notify messages it gets (READY=1, RELOADING=1).
        c.run("systemd-analyze", "log-level", "debug")
        c.write("/etc/systemd/system/walkerd.service.d/hil.conf", DROP_IN)
        c.run("systemctl", "daemon-reload")
        c.run("systemd-run", "--unit=walkersim", "-p", "RuntimeDirectory=walkersim",
              "/usr/bin/walkersim", "--config", CONFIG, "--json", "--record", RECORD,
              "--set", f'walkersim.imu_link="{SIM_DIR}/imu"',
              "--set", f'walkersim.can_link="{SIM_DIR}/can"')
        poll(lambda: c.run("test", "-e", f"{SIM_DIR}/can", check=False).returncode == 0,
             "walkersim's ptys")
        owners = c.run("stat", "-L", "-c", "%n %U:%G %a", f"{SIM_DIR}/imu",
                       f"{SIM_DIR}/can").stdout.split("\n")
        for line in filter(None, owners):
            if not line.endswith(" root:dialout 660"):
                raise CheckFailed(f"walkersim's pty is not root:dialout 0660: {line}")
        return "; ".join(filter(None, owners))

    # --- the checks -------------------------------------------------------------------------
    def check_start(self):
        cur = self.cursor()
        t0 = time.monotonic()
        pid = self.start()
        took = time.monotonic() - t0
        if not pid:
            raise CheckFailed(f"not active (running) after systemctl start: {self.props('ActiveState', 'SubState')}")
        log = self.journal(cur)
        ready = log.find(f"Got notification message from PID {pid} (READY=1")
        started = log.find("Started walkerd.service")
        first_line = log.find("starting (devices of [hal]")
        if ready < 0 or started < 0 or not first_line < ready < started:
            raise CheckFailed(f"the start did not go walkerd running -> READY=1 -> Started "
                              f"(offsets {first_line}, {ready}, {started}): {log[-3000:]}")
        text = self.props("StatusText")["StatusText"]
        if not re.match(r"^(UDP UNAUTHENTICATED, )?(IDLE|TRACK|ACTIVE|SAFE_STOP|FALL_GUARD)", text):
            raise CheckFailed(f"STATUS= does not name the mode: '{text}'")
        return (f"active (running) only after walkerd's READY=1 (systemctl start took "
                f"{took:.1f} s); STATUS=\"{text}\"")

    def check_walkerctl(self):
        s = self.track()
        refused = []
        for args in (("status",), ("arm",), ("mode", "stop")):
            r = self.ctl(*args, user="bob")
            if r.returncode != 1 or "permission denied" not in r.stderr:
                raise CheckFailed(f"bob's walkerctl {' '.join(args)}: exit {r.returncode}: "
                                  f"{r.stderr.strip()}")
            refused.append(" ".join(args))
        msg = self.ctl("arm", user="bob").stderr.strip().splitlines()[-1]
        return (f"alice (group walkerd): arm, mode track -> {s['mode']} (armed {s['armed']}); "
                f"bob refused ({', '.join(refused)}): \"{msg}\"")

    def check_reload(self):
        c = self.c
        pid = self.running_pid()
        original = c.read(CONFIG)
        edited = original.replace("pose_timeout_s = 0.1 ", "pose_timeout_s = 0.15", 1)
        edited = edited.replace("force_rate_weight = 1.0", "force_rate_weight = 2.0", 1)
        if edited.count("pose_timeout_s = 0.15") != 1 or "force_rate_weight = 2.0" not in edited:
            raise CheckFailed("the installed configuration does not have the keys to edit")
        c.write(CONFIG, edited)
        cur = self.cursor()
        c.run("systemctl", "reload", "walkerd")
        log = poll(lambda: (j := self.journal(cur)) and "SIGHUP: reloaded" in j and
                   f"(READY=1" in j[j.find("RELOADING=1"):] and j, "the reload to finish")
        if "SIGHUP: reloaded supervisor.pose_timeout_s = 0.15" not in log:
            raise CheckFailed(f"the reloadable key was not applied: {log[-2000:]}")
        reloading = log.find(f"Got notification message from PID {pid} (RELOADING=1")
        ready = log.find(f"Got notification message from PID {pid} (READY=1", max(reloading, 0))
        if reloading < 0 or ready < reloading:
            raise CheckFailed(f"no RELOADING=1 then READY=1 from walkerd: {log[-2000:]}")
        c.write(CONFIG, edited + "\n[nonsense]\nkey = 1\n")
        cur = self.cursor()
        c.run("systemctl", "reload", "walkerd")
        log = poll(lambda: (j := self.journal(cur)) and "SIGHUP: reload refused" in j and j,
                   "the refused reload")
        time.sleep(1.0)  # anything that would end it now shows
        if self.running_pid() != pid:
            raise CheckFailed("walkerd did not run on after the refused reload")
        c.write(CONFIG, original)
        refused = next(line for line in log.splitlines() if "reload refused" in line)
        return (f"supervisor.pose_timeout_s = 0.15 applied, RELOADING=1 then READY=1 from pid "
                f"{pid}; bad file: \"{refused[:150]}\", still running (pid {pid})")

    def check_stop(self, before_stop=lambda: None):
        s = self.status()
        if not s or s["mode"] != "TRACK":
            self.track()
        base = len(self.record_rows())

        def forces():  # in TRACK again if a stall of the machine stopped the walker meanwhile
            if any(abs(f) > 0.5 for r in self.record_rows()[base:] for f in r[2:6]):
                return True
            if (self.status() or {}).get("mode") not in ("TRACK", None):
                self.track()
            return False

        poll(forces, "walkersim's record of forces in TRACK", timeout=120)
        before_stop()
        at_stop = len(self.record_rows()) - base
        limit = int(self.props("TimeoutStopUSec")["TimeoutStopUSec"].rstrip("s") or 0)
        t0 = time.monotonic()
        self.c.run("systemctl", "stop", "walkerd", timeout=120)
        took = time.monotonic() - t0
        p = self.props("ActiveState", "Result", "ExecMainCode", "ExecMainStatus")
        if p["ActiveState"] != "inactive" or p["Result"] != "success" or p["ExecMainStatus"] != "0":
            raise CheckFailed(f"systemctl stop: {p}")
        rows = self.record_rows()[base:]
        cfg = self.c.read(CONFIG)
        max_force = float(re.search(r"^max_force_n = ([0-9.]+)", cfg, re.M).group(1))
        max_rate = float(re.search(r"^max_rate_nps = ([0-9.]+)", cfg, re.M).group(1))
        rate_hz = float(re.search(r"^rate_hz = ([0-9.]+)", cfg, re.M).group(1))
        step_limit = max_rate / rate_hz
        peak = max(abs(f) for r in rows for f in r[2:6])
        worst = 0.0
        for a, b in zip(rows, rows[1:]):
            # b[1] commands arrived since a: the limiter allows one step per command (0.01 N: the
            # CAN encoding's resolution).
            step = max(abs(b[i] - a[i]) for i in range(2, 6)) / b[1]
            worst = max(worst, step)
        last = rows[-1]
        if peak > max_force + 0.01 or worst > step_limit + 0.011:
            raise CheckFailed(f"forces outside the limits: peak {peak} N (<= {max_force}), step "
                              f"{worst:.2f} N per command (<= {step_limit:.2f})")
        if any(f != 0.0 for f in last[2:6]):
            raise CheckFailed(f"the last command the drives got is not zero: {last}")
        stopping = rows[max(at_stop - 1, 0):]
        at = max(abs(f) for f in stopping[0][2:6])
        braking = max(abs(f) for r in stopping for f in r[2:6])
        released = next(i for i, r in enumerate(stopping) if all(f == 0.0 for f in r[2:6]))
        if any(f != 0.0 for r in stopping[released:] for f in r[2:6]):
            raise CheckFailed("a force came back after the release")
        return (f"exit 0 (Result=success) {took:.1f} s after systemctl stop (TimeoutStopSec "
                f"{limit} s); walkersim's record: peak {peak:.2f} N (<= {max_force:.0f}), "
                f"largest step {worst:.2f} N per command (<= {step_limit:.2f}); at the stop "
                f"{at:.2f} N, braking up to {braking:.2f} N, all four 0 N "
                f"{sum(r[1] for r in stopping[1:released + 1]):.0f} commands later, and so to "
                f"the last")

    def check_recording(self):
        """Issue 23: the service recorded the session as walkerd, into its StateDirectory; the
        closed file reads back whole (walkerctl telemetry, as alice of group walkerd)."""
        rec_dir = "/var/lib/walkerd/recordings"
        listing = self.c.run("stat", "-c", "%U:%G %a %s %n", rec_dir, check=False).stdout.strip()
        files = self.c.run("sh", "-c", f"ls -1 {rec_dir}/walkerd-*.mcap", check=False).stdout.split()
        if not files:
            raise CheckFailed(f"no recording in {rec_dir}: {listing}")
        newest = sorted(files)[-1]
        owner = self.c.run("stat", "-c", "%U %a %s", newest).stdout.split()
        if owner[0] != "walkerd":
            raise CheckFailed(f"{newest} is {owner[0]}'s, not walkerd's")
        r = self.c.run("walkerctl", "telemetry", newest, "-o", "/tmp/recording.csv", check=False)
        if r.returncode != 0 or "closed by its writer" not in r.stderr:
            raise CheckFailed(f"walkerctl telemetry {newest}: exit {r.returncode}: {r.stderr}")
        return (f"{len(files)} recording(s) in {rec_dir} ({listing.split()[0]}), the newest "
                f"{owner[2]} bytes, walkerd's, mode {owner[1]}: {r.stderr.strip()[:220]}")

    def check_sigsegv(self):
        self.start()
        self.track()
        n0 = int(self.props("NRestarts")["NRestarts"])
        pid0 = self.running_pid()
        before = self.status() or {}
        self.c.run("systemctl", "kill", "--kill-who=main", "--signal=SIGSEGV", "walkerd")
        poll(lambda: int(self.props("NRestarts")["NRestarts"]) > n0 and
             self.running_pid() not in (0, pid0), "the restart after SIGSEGV")
        s = self.connected("after SIGSEGV")
        if s["mode"] != "IDLE" or s["armed"]:
            raise CheckFailed(f"after the restart: mode {s['mode']}, armed {s['armed']}")
        return (f"pid {pid0} killed in {before.get('mode')} (armed {before.get('armed')}), "
                f"restarted as pid {self.running_pid()}: "
                f"{s['mode']}, armed {s['armed']}, reconnected (IMU samples "
                f"{s['inputs']['imu']['samples']}, drives {s['inputs']['drives']['bus']})")

    def check_watchdog(self):
        n0 = int(self.props("NRestarts")["NRestarts"])
        pid0 = self.running_pid()
        cur = self.cursor()
        t0 = time.monotonic()
        self.c.run("systemctl", "kill", "--kill-who=main", "--signal=SIGSTOP", "walkerd")
        poll(lambda: int(self.props("NRestarts")["NRestarts"]) > n0 and
             self.running_pid() not in (0, pid0), "the watchdog's restart", timeout=90)
        took = time.monotonic() - t0
        log = self.journal(cur)
        if "Watchdog timeout" not in log:
            raise CheckFailed(f"no watchdog timeout in the journal: {log[-2000:]}")
        s = self.connected("after the watchdog")
        line = next(x for x in log.splitlines() if "Watchdog timeout" in x)
        return (f"SIGSTOP on pid {pid0}: \"{line}\"; back as pid {self.running_pid()} "
                f"{took:.1f} s later, {s['mode']}, reconnected (IMU samples "
                f"{s['inputs']['imu']['samples']})")

    def check_exit2(self):
        c = self.c
        original = c.read(CONFIG)
        bad = re.sub(r"^robot_mass_kg = .*$", "robot_mass_kg = -5.0", original, count=1, flags=re.M)
        if bad == original:
            raise CheckFailed("no robot_mass_kg in the installed configuration")
        c.write(CONFIG, bad)
        try:
            c.run("systemctl", "reset-failed", "walkerd", check=False)
            n0 = int(self.props("NRestarts")["NRestarts"])
            r = c.run("systemctl", "restart", "walkerd", check=False, timeout=90)
            if r.returncode == 0:
                raise CheckFailed("systemctl restart succeeded with robot_mass_kg = -5.0")
            # Not restarted: RestartSec=1s several times over, the unit stays failed.
            end = time.monotonic() + 5.0
            while time.monotonic() < end:
                p = self.props("ActiveState", "NRestarts", "ExecMainStatus")
                if p["ActiveState"] != "failed" or int(p["NRestarts"]) != n0:
                    raise CheckFailed(f"restarted after exit 2: {p}")
                time.sleep(0.5)
            if p["ExecMainStatus"] != "2":
                raise CheckFailed(f"exit status {p['ExecMainStatus']}, not 2")
            status = c.run("systemctl", "status", "walkerd", "--no-pager", "-n", "20",
                           check=False).stdout
            line = next((x for x in status.splitlines() if "robot.robot_mass_kg" in x), None)
            if line is None:
                raise CheckFailed(f"systemctl status does not show the message: {status}")
        finally:
            c.write(CONFIG, original)
            c.run("systemctl", "reset-failed", "walkerd", check=False)
        return (f"exit 2, failed and not restarted (NRestarts {n0} for 5 s); systemctl status: "
                f"\"{line.strip()[:160]}\"")

    def check_journal(self):
        def lines(priority):
            return self.c.run("journalctl", "--no-pager", "-o", "cat", "-u", "walkerd", "-p",
                              priority).stdout
        err, warning, info = lines("err"), lines("warning"), lines("info")
        checks = [("SIGHUP: reload refused", err, True), ("SIGHUP: not reloaded", warning, True),
                  ("SIGHUP: not reloaded", err, False), ("starting (devices of [hal]", info, True),
                  ("starting (devices of [hal]", warning, False)]
        for text, where, present in checks:
            if (text in where) != present:
                raise CheckFailed(f"'{text}' {'missing from' if present else 'in'} a journal "
                                  f"priority's lines")
        return (f"-p err: {len(err.splitlines())} lines (the refused reload), -p warning: "
                f"{len(warning.splitlines())} (+ the key that needs a restart), -p info: "
                f"{len(info.splitlines())} (+ the start); each line at its level")

    def check_security(self):
        if not self.running_pid():
            self.start()
        out = self.c.run("systemd-analyze", "security", "walkerd", "--no-pager").stdout
        m = re.search(r"Overall exposure level for walkerd.service: ([0-9.]+) (\S+)", out)
        if not m:
            raise CheckFailed(f"no overall exposure in: {out[-1000:]}")
        if float(m.group(1)) > 2.0:
            raise CheckFailed(f"exposure {m.group(1)} > 2.0")
        return f"the running unit (with its drop-in): overall exposure {m.group(1)} {m.group(2)}"

    def check_walkersim(self, killed):
        """walkersim's own count of the exclusive flags it cleared: one per walkerd killed."""
        cur = self.cursor()
        self.c.run("systemctl", "stop", "walkersim", timeout=60)
        out = self.c.run("journalctl", "--no-pager", "-o", "cat", "-u", "walkersim",
                         "--after-cursor", cur).stdout
        text = out[out.index("{"):out.rindex("}") + 1]
        stats = json.loads(text)
        released = {d: stats[d]["exclusive_releases"] for d in ("imu", "can")}
        if min(released.values()) < killed:
            raise CheckFailed(f"walkersim cleared {released} exclusive flags, {killed} walkerd "
                              f"were killed holding them")
        return (f"walkersim cleared the exclusive flags of the {killed} walkerd killed holding "
                f"its ptys: {released}; IMU samples {stats['imu']['samples']}, lost to nobody "
                f"reading {stats['imu']['overflow_bytes']} bytes")

    def check_prometheus(self):
        """node_exporter's textfile collector + Prometheus inside the container, walkerd's
        metrics asked of Prometheus' HTTP API (the clinic's set-up, docs/metrics.md)."""
        c = self.c
        if not self.running_pid():
            self.start()
        c.write("/etc/prometheus/prometheus.yml",
                "global:\n  scrape_interval: 2s\nscrape_configs:\n  - job_name: node\n"
                "    static_configs:\n      - targets: ['127.0.0.1:9100']\n")
        c.run("systemctl", "start", "prometheus-node-exporter", "prometheus", timeout=90)

        def query(q):
            r = c.run("curl", "-fsS", "-G", "--data-urlencode", f"query={q}",
                      "http://127.0.0.1:9090/api/v1/query", check=False)
            return json.loads(r.stdout)["data"]["result"] if r.returncode == 0 else None

        poll(lambda: (v := query('up{job="node"}')) and v[0]["value"][1] == "1",
             "Prometheus scraping node_exporter", timeout=90, every=1.0)
        found = {}
        for metric in ("walkerd_mode", "walkerd_loop_overruns_total"):
            try:
                found[metric] = poll(lambda m=metric: query(m), f"{metric} in Prometheus",
                                     timeout=20, every=1.0)
            except CheckFailed as e:
                raise CheckFailed(f"{e}: Prometheus has no {metric} (node_exporter's textfile "
                                  f"collector got no walkerd metrics)") from None
        return "; ".join(f"{m}: {[(r['metric'], r['value'][1]) for r in v]}"
                         for m, v in found.items())


# The refusals walkerd meets under the unit that are not the filter refusing something walkerd
# needs, each with its reason. Any other EPERM, ENOSYS or EACCES fails the check.
EXPLAINED = [
    (r"^clone3\(.*= -1 ENOSYS",
     "clone3 answered ENOSYS by systemd's filter on purpose (RestrictNamespaces= can inspect "
     "clone's flags, not clone3's), and glibc starts the thread with clone"),
    (r"^setsockopt\(.*SO_SNDBUFFORCE.*= -1 EPERM",
     "libsystemd asks for an 8 MiB send buffer on its journal socket with SO_SNDBUFFORCE, the "
     "kernel's CAP_NET_ADMIN check refuses, the default buffer stays"),
    (r"^setsockopt\(.*SO_RCVBUFFORCE.*= -1 EPERM",
     "walkerd's UDP receiver asks for hal.udp.receive_buffer_kib with SO_RCVBUFFORCE first (it "
     "passes net.core.rmem_max with CAP_NET_ADMIN, which the unit does not grant), then with "
     "SO_RCVBUF, capped at rmem_max (one warning when that is less)"),
]


class SyscallTrace:
    """strace -ff of the container's systemd and what it forks, from the host: walkerd from its
    fork to its exit, every thread, with each call's result."""

    def __init__(self, c, folder):
        self.c = c
        self.folder = folder
        os.makedirs(folder, exist_ok=True)
        self.proc = subprocess.Popen(["strace", "-f", "-ff", "-qq", "-o", f"{folder}/t", "-p",
                                      str(c.leader)], stderr=subprocess.DEVNULL)
        time.sleep(1.0)  # attached
        self.tids = set()

    def note_walkerd(self):
        """Remembers walkerd's threads (host tids) while it runs."""
        pid = int(self.c.run("systemctl", "show", "walkerd", "-p", "MainPID",
                             "--value").stdout.strip())
        host = self.c.host_pid(pid)
        if host is None:
            raise CheckFailed(f"walkerd's pid {pid} not found from the host")
        self.main = host
        self.tids |= {int(t) for t in os.listdir(f"/proc/{host}/task")}

    def stop(self):
        self.proc.send_signal(signal.SIGINT)  # detaches from every traced process
        self.proc.wait(60)

    def verdict(self, allowed):
        names, refused, explained = {}, [], {}
        for tid in sorted(self.tids):
            try:
                text = open(f"{self.folder}/t.{tid}").read()
            except OSError:
                continue
            if tid == self.main:  # before its execve the process is systemd setting it up
                text = text[text.find('execve("/usr/bin/walkerd"'):]
            for line in text.splitlines():
                m = re.match(r"^([a-z_0-9]+)\(", line)
                if not m:
                    continue
                names[m.group(1)] = names.get(m.group(1), 0) + 1
                e = re.search(r"= -1 (EPERM|ENOSYS|EACCES) ", line)
                if e:
                    why = next((w for pattern, w in EXPLAINED if re.search(pattern, line)), None)
                    if why is None:
                        refused.append(line[:200])
                    else:
                        explained[why] = explained.get(why, 0) + 1
        outside = sorted(n for n in names if n not in allowed)
        with open(f"{self.folder}/calls.txt", "w") as f:
            f.writelines(f"{n} {k}\n" for n, k in sorted(names.items()))
        if not names:
            raise CheckFailed("strace saw no call of walkerd")
        if outside or refused:
            raise CheckFailed(f"calls outside SystemCallFilter=: {outside}; refused (EPERM, "
                              f"ENOSYS, EACCES) and not explained: {refused}")
        return (f"{len(names)} distinct calls in {len(self.tids)} threads, all in the unit's "
                f"SystemCallFilter=; refused only as explained: "
                f"{'; '.join(f'{k} x{n}' for k, n in explained.items()) or 'none'} "
                f"(list: {self.folder}/calls.txt)")


def build_package(build, work, version, cpack):
    out = os.path.join(work, "package")
    shutil.rmtree(out, ignore_errors=True)
    with open(os.path.join(work, "cpack.log"), "w") as log:
        subprocess.run([cpack, "--config", os.path.join(build, "CPackConfig.cmake"), "-B", out],
                       stdout=log, stderr=subprocess.STDOUT, check=True)
    arch = subprocess.run(["dpkg", "--print-architecture"], capture_output=True, text=True,
                          check=True).stdout.strip()
    deb = f"walkerd_{version}-1_{arch}.deb"
    depends = subprocess.run(["dpkg-deb", "-f", os.path.join(out, deb), "Depends"],
                             capture_output=True, text=True, check=True).stdout.strip()
    return out, deb, depends


def preflight():
    if os.geteuid() != 0:
        skip("system test needs root (systemd-nspawn boots the Debian root)")
    for tool, package in (("systemd-nspawn", "systemd-container"), ("nsenter", "util-linux"),
                          ("strace", "strace"), ("dpkg-deb", "dpkg")):
        if shutil.which(tool) is None:
            skip(f"system test: {tool} not installed (Debian package {package}; "
                 f"tools/install-deps.sh)")
    if subprocess.run(["unshare", "--mount", "--pid", "--fork", "true"],
                      stderr=subprocess.DEVNULL).returncode != 0:
        skip("system test: systemd-nspawn cannot run here (no mount and pid namespaces: needs "
             "CAP_SYS_ADMIN)")


def main():
    build, _src, version, cpack = sys.argv[1:5]
    preflight()
    work = os.path.join(os.path.abspath(build), "system_test")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    t_start = time.monotonic()
    package_dir, deb, depends = build_package(build, work, version, cpack)
    try:
        root, built_s = system_root.ensure(depends, os.path.join(work, "root-build.log"),
                                           say=lambda m: print(f"system-test: {m}", flush=True))
    except system_root.Unavailable as e:
        skip(f"system test: {e}")
    print(f"system-test: root {root} ({'built in %.0f s' % built_s if built_s else 'cached'})",
          flush=True)
    t_boot = time.monotonic()
    c = Container(root, f"walkerd-st-{os.getpid()}", os.path.join(work, "nspawn.log"),
                  binds=[(package_dir, PACKAGE_DIR)])
    t = SystemTest(c, work)
    try:
        state = c.wait_booted()
        print(f"system-test: booted ({state}) in {time.monotonic() - t_boot:.1f} s", flush=True)
        if not (t.result("package", True, lambda: t.install(deb)) and
                t.result("hil", True, t.set_up_hil)):
            raise CheckFailed("the package or walkersim could not be set up")
        trace = SyscallTrace(c, os.path.join(work, "strace"))
        try:
            t.result("start", True, t.check_start)
            t.result("walkerctl", True, t.check_walkerctl)
            t.result("reload", True, t.check_reload)
            t.result("stop", True, lambda: t.check_stop(before_stop=trace.note_walkerd))
        finally:
            trace.stop()
        allowed = set(t.props("SystemCallFilter")["SystemCallFilter"].split())
        t.result("syscalls", True, lambda: trace.verdict(allowed))
        t.result("recording", True, t.check_recording)
        t.result("sigsegv", True, t.check_sigsegv)
        t.result("watchdog", True, t.check_watchdog)
        t.result("exit2", True, t.check_exit2)
        t.result("journal", True, t.check_journal)
        t.result("security", True, t.check_security)
        t.result("prometheus", PROMETHEUS_JUDGED, t.check_prometheus)
        t.result("walkersim", True, lambda: t.check_walkersim(killed=2))
    except CheckFailed as e:
        print(f"system-test: stopped: {e}")
        t.results.append(("set-up", "FAIL", True))
    finally:
        with open(os.path.join(work, "journal.txt"), "w") as f:
            f.write(c.run("journalctl", "--no-pager", "-o", "short-monotonic", check=False,
                          timeout=60).stdout if c.leader else "")
        c.stop()
    judged = [(n, v) for n, v, j in t.results if j]
    failed = [n for n, v in judged if v != "PASS"]
    reported = [n for n, v, j in t.results if not j]
    print(f"system-test: {len(judged) - len(failed)} of {len(judged)} judged checks passed"
          f"{', failed: ' + ', '.join(failed) if failed else ''}"
          f"{'; reported, not judged: ' + ', '.join(reported) if reported else ''}; root "
          f"{'built in %.0f s' % built_s if built_s else 'cached'}, whole test "
          f"{time.monotonic() - t_start:.0f} s (logs: {work})")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
