#!/usr/bin/python3
"""The fault-injection matrix (issue 13): walkerd against walkersim over real pseudo-terminals
(IMU, SLCAN) and UDP loopback, one row per fault. Each row starts both programs, brings the
walker into TRACK, injects its fault at a known instant (walkersim's fault schedule on stdin;
walkersim logs the CLOCK_MONOTONIC instant it took effect) and checks, from walkerd's own
telemetry (one record per cycle, t_s on CLOCK_MONOTONIC) and `walkerctl status`:

  - the expected mode, reached within the row's bound counted in cycles from the detection
    instant (below), never in wall-clock time;
  - every cycle's forces within limits.max_force_n, every step within limits.max_rate_nps;
  - no crash: walkerd alive until the SIGTERM, then exit 0; walkersim alive;
  - nothing written lost: one telemetry record per cycle (no gap in t_s), 0 records dropped;
  - the row's counter in `walkerctl status` moved.

Detection instant ("the earliest cycle a correct daemon could know"): for an input that stops
(unplug, stall, mute, NaN datagrams that are all refused, silent drives), the first cycle whose
age of that input passes its supervisor.*_timeout_s; for a fault that arrives (bad values,
error frames), the first cycle at or after walkersim's injection instant. The reaction is the
number of cycles (and ms on the loop clock) from that cycle to the first cycle in the expected
mode.

  fault_matrix.py --bin build/bin --config config/walkerd.toml --row imu_stall   (one row: ctest)
  fault_matrix.py --bin build/bin --config config/walkerd.toml --doc docs/fault_matrix.md
                                                                  (every row: make fault-matrix)
Waits are bounded hang guards (generous, wall clock); no check depends on how fast the
machine is. Exit 0 when every row run passed, 1 otherwise (each failure says why).
"""
import argparse
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from walker_rig import (device_args, flood_control_socket, free_udp_port,  # noqa: E402
                        poll, start_walkersim)

SAFE_STOP, TRACK = 4, 1
HANG_GUARD_S = 60.0
FULL_AT = 256 * 1024  # bytes: the telemetry row's "disk" (RLIMIT_FSIZE) fills after ~4 s  # only against a hang: every wait ends as soon as what it waits for happens


class RowFailure(Exception):
    pass


class Disturbed(RowFailure):
    """The machine, not the fault, stopped the walker (an overrun streak, an input that timed
    out before the injection): the run says nothing about the row and is run again."""


ATTEMPTS = 3  # runs of a row before a disturbed machine is the row's failure
OVERRUNS = 16  # control::Cause::kOverruns

def wait_for(predicate, what, timeout=HANG_GUARD_S):
    value = poll(predicate, timeout)
    if not value:
        raise RowFailure(f"timed out waiting for {what}")
    return value


def get(d, path):
    for k in path.split("."):
        d = d[k]
    return d


# A row: name, the input, the fault line for walkersim (KIND@0[+D][=V]), what is expected,
# the telemetry age column whose timeout is the detection instant (None: the injection
# instant), the counter in `walkerctl status` that must move, and the bound in cycles.
# expect: "safe_stop" (mode 4 within the bound, latched) or "track" (TRACK all along).
ROWS = [
    dict(name="imu_unplug", input="IMU serial", what="unplug (pty closed 1 s)",
         fault="imu_unplug@0+1", expect="safe_stop", age="imu_age_s", timeout="imu_timeout_s",
         counter="inputs.imu.disconnects"),
    dict(name="imu_stall", input="IMU serial", what="stall 0.5 s, then the backlog",
         fault="imu_stall@0+0.5", expect="safe_stop", age="imu_age_s", timeout="imu_timeout_s",
         counter="transitions.IMU timeout"),
    dict(name="imu_burst", input="IMU serial", what="burst: 50 ms stall, 20 samples at once",
         fault="imu_stall@0+0.05", expect="track", counter="inputs.imu.samples",
         unchanged=["inputs.imu.lost", "inputs.imu.checksum_errors"]),
    dict(name="imu_garbage", input="IMU serial", what="garbage bytes, 1 % of cycles, 2 s",
         fault="imu_garbage@0+2=0.01", expect="track", counter="inputs.imu.resyncs",
         unchanged=["inputs.imu.lost"]),
    dict(name="imu_checksum_1", input="IMU serial", what="bad checksums, 1 % of cycles, 2 s",
         fault="imu_checksum@0+2=0.01", expect="track", counter="inputs.imu.checksum_errors"),
    dict(name="imu_checksum_50", input="IMU serial", what="bad checksums, 50 % of cycles",
         fault="imu_checksum@0+2=0.5", expect="safe_stop", storm=0.5 * 4, spread=5,
         counter="transitions.checksum error storm"),
    dict(name="imu_clock_jump", input="IMU serial", what="sender clock jumps +5 s (0x50)",
         fault="imu_time_jump@0=5000", expect="track", counter="inputs.imu.lost"),
    dict(name="imu_clock_back", input="IMU serial", what="sender clock set back 5 s (0x50)",
         fault="imu_time_jump@0=-5000", expect="track", counter="inputs.imu.time_backwards",
         unchanged=["inputs.imu.lost"]),
    dict(name="pose_stall", input="UDP pose", what="camera stops sending 1 s",
         fault="udp_mute@0+1=pose", expect="safe_stop", age="pose_age_s",
         timeout="pose_timeout_s", counter="transitions.robot pose (camera) timeout"),
    dict(name="pose_nan", input="UDP pose", what="NaN velocities 1 s",
         fault="udp_nan@0+1=pose", expect="safe_stop", age="pose_age_s",
         timeout="pose_timeout_s", counter="inputs.udp.rejected_by.non_finite"),
    dict(name="pose_replayed", input="UDP pose+speed", what="every datagram replayed, 1 s",
         fault="udp_duplicate@0+1=1", expect="track", counter="inputs.udp.rejected_by.replayed"),
    dict(name="udp_clock_jump", input="UDP pose+speed", what="sender clock jumps back (seq -1e6)",
         fault="udp_seq_jump@0=-1000000", expect="safe_stop", age="pose_age_s",
         timeout="pose_timeout_s", counter="inputs.udp.rejected_by.out_of_order"),
    dict(name="pose_jump_once", input="UDP pose", what="pose jumps 0.5 m for one or two datagrams",
         fault="udp_pose_jump@0+0.015=0.5", expect="track", counter="inputs.udp.pose_implausible"),
    dict(name="pose_turn_once", input="UDP pose", what="pose turns 90° for one or two datagrams",
         fault="udp_pose_turn@0+0.015=90", expect="track", counter="inputs.udp.pose_implausible"),
    dict(name="pose_jump", input="UDP pose", what="pose jumps 0.5 m and stays",
         fault="udp_pose_jump@0=0.5", expect="safe_stop", age="pose_age_s",
         timeout="pose_timeout_s", counter="inputs.udp.pose_implausible"),
    dict(name="pose_turn", input="UDP pose", what="pose turns 90° and stays",
         fault="udp_pose_turn@0=90", expect="safe_stop", age="pose_age_s",
         timeout="pose_timeout_s", counter="inputs.udp.pose_implausible"),
    dict(name="speed_stall", input="UDP speed", what="IR sensor stops sending 1 s",
         fault="udp_mute@0+1=speed", expect="safe_stop", age="speed_age_s",
         timeout="speed_timeout_s", counter="transitions.patient speed (IR) timeout"),
    dict(name="speed_nan", input="UDP speed", what="NaN velocities 1 s",
         fault="udp_nan@0+1=speed", expect="safe_stop", age="speed_age_s",
         timeout="speed_timeout_s", counter="inputs.udp.rejected_by.non_finite"),
    dict(name="can_silent", input="CAN (SLCAN)", what="drives stop answering 1 s",
         fault="can_silent@0+1", expect="safe_stop", age="drive_age_s",
         timeout="drive_timeout_s", counter="inputs.drives.silent_events"),
    dict(name="can_errors", input="CAN (SLCAN)", what="error replies (BEL), 2 % of frames, 2 s",
         fault="can_error@0+2=0.02", expect="track", counter="inputs.drives.error_frames"),
    dict(name="can_error_passive", input="CAN (SLCAN)", what="error-passive (F flags 0x20), 1 s",
         fault="can_flags@0+1=0x20", expect="track", counter="inputs.drives.tx_frames",
         bus_during="passive"),
    dict(name="can_freeze", input="CAN (SLCAN)", what="feedback frozen at the onset's speeds",
         fault="can_freeze@0", expect="safe_stop", disagreement=True,
         counter="transitions.drive feedback disagrees with the camera"),
    dict(name="can_bus_off", input="CAN (SLCAN)", what="bus-off: every frame refused, none in",
         fault="can_bus_off@0+1", expect="safe_stop", age="drive_age_s",
         timeout="drive_timeout_s", storm=2.0, counter="inputs.drives.error_frames"),
]


def config_values(cfg):
    """The few configuration values the checks need (the file walkerd and walkersim read)."""
    import tomllib
    with open(cfg, "rb") as f:
        c = tomllib.load(f)
    return {"rate_hz": c["loop"]["rate_hz"], "max_force_n": c["limits"]["max_force_n"],
            "max_rate_nps": c["limits"]["max_rate_nps"], "supervisor": c["supervisor"],
            "decel": c["stop"]["decel_mps2"], "plausibility": c["plausibility"],
            "robot": c["robot"], "overrun_streak": c["loop"]["overrun_streak"]}


def rim_speeds(robot, vx, vy, w, th):
    """The rim speeds r = B(θ)ᵀ K(θ) ξ a body velocity implies (RobotModel::rimSpeeds, SPEC §3),
    written again here as the row's independent oracle."""
    r0, beta, L = robot["cog_offset_m"], robot["cog_direction_rad"], robot["wheel_distance_m"]
    gx, gy = r0 * math.cos(beta), r0 * math.sin(beta)
    s, c = math.sin(th), math.cos(th)
    kx, ky = vx - (gx * s + gy * c) * w, vy + (gx * c - gy * s) * w
    return (-s * kx + c * ky + (L - gx) * w, c * kx + s * ky - (L - gy) * w,
            -s * kx + c * ky - (L + gx) * w, c * kx + s * ky + (L + gy) * w)


def disagreement_detected(rows, k_from, cv):
    """The first record by which the drives' feedback has disagreed with the camera by more than
    plausibility.drive_tolerance_mps for longer than drive_disagreement_s (docs/supervisor.md)."""
    p, period = cv["plausibility"], 1.0 / cv["rate_hz"]
    run = 0.0
    for k in range(k_from, len(rows)):
        r = rows[k]
        fresh = r["pose_age_s"] <= cv["supervisor"]["pose_timeout_s"] and \
            r["drive_age_s"] <= cv["supervisor"]["drive_timeout_s"]
        implied = rim_speeds(cv["robot"], r["meas_vx"], r["meas_vy"], r["meas_vth"], r["meas_th"])
        off = max(abs(r[f"wheel_v{i + 1}"] - implied[i]) for i in range(4))
        run = run + period if fresh and off > p["drive_tolerance_mps"] else 0.0
        if run > p["drive_disagreement_s"] + 0.5 * period:
            return k
    return None


class Rig:
    """walkersim (fault lines on its stdin) and walkerd on its devices, in TRACK."""

    def __init__(self, bin_dir, cfg, work, sim_sets=(), walkerd_sets=(), model=None, start=True):
        self.bin, self.cfg, self.work = bin_dir, cfg, work
        self.model = model or os.path.join(os.path.dirname(os.path.abspath(cfg)), "fall_model.bin")
        self.port = free_udp_port()
        self.sock = os.path.join(work, "walkerd.sock")
        self.telemetry = os.path.join(work, "telemetry.csv")
        try:
            self.sim, self.sim_out = start_walkersim(
                bin_dir, cfg, work, self.port, 0, HANG_GUARD_S,
                ["--fault-stdin", *sum((["--set", s] for s in sim_sets), [])], subprocess.PIPE)
        except RuntimeError as e:
            raise RowFailure(str(e))
        self.walkerd = None
        if start:
            self.start_walkerd(walkerd_sets)

    def start_walkerd(self, sets=(), telemetry=None, file_size_limit=None):
        def limit():  # a file-size limit: the telemetry's disk is full at that size
            import resource
            resource.setrlimit(resource.RLIMIT_FSIZE, (file_size_limit, file_size_limit))
        self.d_out = open(os.path.join(self.work, "walkerd.out"), "a+")
        self.d_err = open(os.path.join(self.work, "walkerd.err"), "a+")
        self.walkerd = subprocess.Popen(
            [os.path.join(self.bin, "walkerd"), "--config", self.cfg, "--control-socket", self.sock,
             "--telemetry", telemetry or self.telemetry, "--set", f'fall.model_file="{self.model}"',
             "--set", f'daemon.flight_recorder="{os.path.join(self.work, "flight.wfr")}"',
             "--set", f'daemon.flight_recorder_copy="{os.path.join(self.work, "flight.disk.wfr")}"',
             *device_args(self.work, self.port), *sum((["--set", s] for s in sets), [])],
            stdout=self.d_out, stderr=self.d_err, preexec_fn=limit if file_size_limit else None)
        wait_for(lambda: os.path.exists(self.sock) or self.walkerd.poll() is not None,
                 "the control socket")
        self.alive("starting")

    @staticmethod
    def read(f):
        f.flush()
        f.seek(0)
        return f.read()

    def sim_text(self):
        return self.read(self.sim_out)

    def log(self):
        return self.read(self.d_err)

    def alive(self, when):
        if self.walkerd.poll() is not None:
            raise RowFailure(f"walkerd exited ({self.walkerd.returncode}) {when}: {self.log()[-2000:]}")
        if self.sim.poll() is not None:
            raise RowFailure(f"walkersim exited {when}: {self.sim_text()[-2000:]}")

    def ctl(self, *args, check=True):
        r = subprocess.run([os.path.join(self.bin, "walkerctl"), "--socket", self.sock, *args],
                           capture_output=True, text=True, timeout=30)
        if check and r.returncode != 0:
            raise RowFailure(f"walkerctl {' '.join(args)}: exit {r.returncode}: {r.stderr.strip()}")
        return r

    def status(self):
        r = self.ctl("status", "--json", check=False)
        return json.loads(r.stdout) if r.returncode == 0 else None

    def into_track(self, settle_cycles):
        wait_for(lambda: (self.status() or {}).get("health") == "none", "fresh inputs")
        self.ctl("arm")
        self.ctl("mode", "track")
        wait_for(lambda: (self.status() or {}).get("mode") == "TRACK", "TRACK")
        start = self.status()["loop"]["cycles"]
        # Moving before the fault: the join has the walker under way after a second.
        s = wait_for(lambda: (lambda s: s if s["loop"]["cycles"] >= start + settle_cycles
                              else None)(self.status()), "TRACK cycles")
        if s["mode"] != "TRACK":
            raise Disturbed(f"stopped before the fault: {s['mode']} ({s['latched_fault']})")

    def sim_overruns(self):
        """walkersim's own stalls (> 100 ms behind: the machine held it), from its final JSON."""
        text = self.sim_text()
        start = text.find("\n{")
        return json.loads(text[start:])["overruns"] if start >= 0 else 0

    def inject(self, line):
        """Sends the fault line; returns the CLOCK_MONOTONIC ns walkersim logged for it."""
        marker = f"walkersim: fault {line} on at "
        self.sim.stdin.write(line + "\n")
        self.sim.stdin.flush()
        text = wait_for(lambda: marker in self.sim_text() and self.sim_text(), f"walkersim's log of {line}")
        return int(text.split(marker, 1)[1].split()[0])

    def stop(self):
        rc = None
        if self.walkerd is not None and self.walkerd.poll() is None:
            self.walkerd.send_signal(signal.SIGTERM)
            try:
                rc = self.walkerd.wait(HANG_GUARD_S)
            except subprocess.TimeoutExpired:
                self.walkerd.kill()
                raise RowFailure("walkerd did not exit after SIGTERM")
        elif self.walkerd is not None:
            rc = self.walkerd.returncode
        if self.sim.poll() is None:
            self.sim.stdin.close()
            self.sim.send_signal(signal.SIGTERM)
            self.sim.wait(HANG_GUARD_S)
        return rc


def read_csv(path):
    """The telemetry's complete lines (a daemon killed mid-write leaves at most one partial line,
    which was never written whole: it is not data lost)."""
    with open(path) as f:
        header = f.readline().strip().split(",")
        return [dict(zip(header, map(float, line.split(",")))) for line in f
                if line.endswith("\n") and line.strip()]


def check_records(rows, cv, where, skipped=None):
    """Forces within limits at every cycle, and one record per cycle: a gap between deadlines
    is a whole number of periods, and the periods missing are deadlines walkerd skipped (an
    overrun; `skipped` is its loop.skipped_deadlines), never records lost."""
    period = 1.0 / cv["rate_hz"]
    step = cv["max_rate_nps"] * period
    worst_f = worst_step = 0.0
    missing = 0
    for i, r in enumerate(rows):
        for w in range(1, 5):
            f = r[f"f{w}_cmd"]
            if not math.isfinite(f) or abs(f) > cv["max_force_n"] + 1e-9:
                raise RowFailure(f"{where}: wheel {w} force {f} N at t {r['t_s']:.3f}")
            worst_f = max(worst_f, abs(f))
            if i > 0:
                d = abs(f - rows[i - 1][f"f{w}_cmd"])
                if d > step + 1e-6:
                    raise RowFailure(f"{where}: wheel {w} force step {d:.2f} N > {step:.2f} N")
                worst_step = max(worst_step, d)
        if i > 0:
            periods = (r["t_s"] - rows[i - 1]["t_s"]) / period
            if periods < 0.5 or abs(periods - round(periods)) > 0.01:
                raise RowFailure(f"{where}: records {periods:.3f} periods apart at t {r['t_s']:.3f}")
            missing += round(periods) - 1
    if skipped is not None and missing > skipped:
        raise RowFailure(f"{where}: {missing} periods without a record, {skipped} skipped deadlines")
    return worst_f, worst_step


def peak_decel(rows, k_from, rate_hz):
    """The largest deceleration of the measured speed over 0.2 s windows once stopping."""
    n = max(1, int(round(0.2 * rate_hz)))
    speeds = [math.hypot(r["meas_vx"], r["meas_vy"]) for r in rows]
    worst = 0.0
    for k in range(k_from, len(rows) - n):
        if rows[k]["mode"] != SAFE_STOP or rows[k]["phase"] != 1:
            continue
        worst = max(worst, (speeds[k] - speeds[k + n]) / (n / rate_hz))
    return worst


def run_fault_row(row, bin_dir, cfg, work, cv):
    rig = Rig(bin_dir, cfg, work)
    result = {}
    try:
        rig.into_track(settle_cycles=int(cv["rate_hz"]))
        before = rig.status()
        if before["mode"] != "TRACK" or before["health"] != "none":
            raise Disturbed(f"not tracking healthily before the fault: {before['mode']}, "
                            f"{before['latched_fault'] or before['health']}")
        t_inj = rig.inject(row["fault"]) * 1e-9
        if row["expect"] == "safe_stop":
            wait_for(lambda: (rig.status() or {}).get("mode") == "SAFE_STOP", "SAFE_STOP")
            wait_for(lambda: rig.status()["phase"] == "released", "the forces released")
            after = rig.status()
        else:
            bus_seen = None
            # Past the fault's end (each fault line here lasts at most 2 s), counted in cycles.
            end = before["loop"]["cycles"] + int(3 * cv["rate_hz"])
            while True:
                s = rig.status()
                if row.get("bus_during") and bus_seen is None and \
                        s["inputs"]["drives"]["bus"] == row["bus_during"]:
                    bus_seen = s["inputs"]["drives"]["bus"]
                if s["loop"]["cycles"] >= end:
                    break
                rig.alive("during the fault")
                time.sleep(0.02)
            after = rig.status()
            if row.get("bus_during") and bus_seen is None:
                raise RowFailure(f"the bus never read {row['bus_during']} during the fault")
        rig.alive("after the fault")
    finally:
        rc = rig.stop()
    if rc != 0:
        raise RowFailure(f"walkerd exit {rc} after SIGTERM: {rig.log()[-2000:]}")
    moved = get(after, row["counter"]) if not row["counter"].startswith("transitions.") else \
        after["transitions"].get(row["counter"].split(".", 1)[1], 0)
    was = get(before, row["counter"]) if not row["counter"].startswith("transitions.") else \
        before["transitions"].get(row["counter"].split(".", 1)[1], 0)
    if not moved > was:
        if row["expect"] == "safe_stop" and (after["latched_fault"] or "") == "deadline overrun streak":
            raise Disturbed("an overrun streak stopped the walker")
        raise RowFailure(f"{row['counter']} did not move ({was} -> {moved})")
    for path in row.get("unchanged", []):
        if get(after, path) != get(before, path):
            raise RowFailure(f"{path} changed: {get(before, path)} -> {get(after, path)}")
    if after["loop"]["records_dropped"] != 0:
        raise RowFailure(f"{after['loop']['records_dropped']} telemetry records dropped")

    rows = read_csv(rig.telemetry)
    # Gaps are judged up to the last status read (its skipped deadlines); the forces to the end.
    counted = [r for r in rows if r["t_s"] <= after["t_s"]]
    check_records(counted, cv, row["name"], after["loop"]["skipped_deadlines"])
    worst_f, worst_step = check_records(rows, cv, row["name"])
    k_inj = next((k for k, r in enumerate(rows) if r["t_s"] >= t_inj), None)
    if k_inj is None:
        raise RowFailure("no telemetry record after the injection")
    if any(r["mode"] == SAFE_STOP for r in rows[:k_inj]):
        raise Disturbed("SAFE_STOP before the fault")
    stops = [r for r in rows[k_inj:] if r["mode"] == SAFE_STOP and r["t_s"] <= after["t_s"]]
    if stops and int(stops[0]["cause"]) == OVERRUNS:
        raise Disturbed("an overrun streak stopped the walker")
    result.update(counter=f"{row['counter']} {was} → {moved}", max_force=worst_f,
                  max_step=worst_step)
    if row.get("bus_during"):
        result["counter"] = f"inputs.drives.bus \"{row['bus_during']}\" during the fault; " + \
            result["counter"]
    if row["expect"] == "track":
        # Up to the last status read before the SIGTERM (whose controlled stop follows).
        bad = [r for r in rows[k_inj:] if r["mode"] != TRACK and r["t_s"] <= after["t_s"]]
        if bad and (int(bad[0]["cause"]) == OVERRUNS or rig.sim_overruns() > 0):
            raise Disturbed(f"left TRACK (cause {bad[0]['cause']:.0f}) on a machine that stalled "
                            f"walkerd or walkersim ({rig.sim_overruns()} walkersim overruns)")
        if bad:
            raise RowFailure(f"left TRACK at t {bad[0]['t_s']:.3f} (mode {bad[0]['mode']:.0f}, "
                             f"cause {bad[0]['cause']:.0f})")
        result.update(mode="TRACK kept", reaction=None)
        return result
    k_stop = next((k for k in range(k_inj, len(rows)) if rows[k]["mode"] == SAFE_STOP), None)
    if k_stop is None:
        raise RowFailure("no SAFE_STOP in the telemetry")
    # The earliest of the row's detectable instants.
    k_det, detection = k_inj, "injection"
    if row.get("age"):
        timeout = cv["supervisor"][row["timeout"]]
        k_det = next((k for k in range(k_inj, len(rows)) if rows[k][row["age"]] > timeout), None)
        if k_det is None:
            raise RowFailure(f"{row['age']} never passed {timeout} s, yet SAFE_STOP")
        detection = f"{row['age']} > {timeout} s"
    if row.get("disagreement"):
        k_det = disagreement_detected(rows, k_inj, cv)
        if k_det is None:
            raise RowFailure("the feedback never disagreed with the camera long enough, yet SAFE_STOP")
        detection = (f"|wheel - camera| > {cv['plausibility']['drive_tolerance_mps']} m/s for "
                     f"> {cv['plausibility']['drive_disagreement_s']} s "
                     f"({(rows[k_det]['t_s'] - rows[k_inj]['t_s']):.2f} s after the injection)")
    if row.get("storm"):
        # An error storm is detectable once supervisor.crc_storm_errors errors arrived: at
        # `storm` errors per cycle on average, that many cycles after the injection. Random
        # errors (a probability below 1) arrive that many cycles late or early by chance: the
        # row allows `spread` cycles either way (3 standard deviations of the binomial count).
        need = math.ceil(cv["supervisor"]["crc_storm_errors"] / row["storm"])
        storm_text = f"injection + {need} cycles ({cv['supervisor']['crc_storm_errors']} errors)"
        if not row.get("age") or k_inj + need < k_det:
            k_det, detection = k_inj + need, storm_text
        else:
            detection += f" (storm: {storm_text})"
    reaction = k_stop - k_det
    bound = 3 + row.get("spread", 0)
    if not -row.get("spread", 0) - 3 <= reaction <= bound:
        raise RowFailure(f"SAFE_STOP {reaction} cycles from the detection instant (bound {bound})")
    cause = int(rows[k_stop]["cause"])
    result.update(mode=f"SAFE_STOP ({after['latched_fault']})", reaction=reaction,
                  reaction_ms=(rows[k_stop]["t_s"] - rows[max(k_det, 0)]["t_s"]) * 1e3
                  if k_det <= k_stop else (rows[k_stop]["t_s"] - rows[k_det]["t_s"]) * 1e3,
                  detection=detection, cause=cause,
                  decel=peak_decel(rows, k_stop, cv["rate_hz"]))
    # The measured deceleration is reported, not judged: it is the camera's velocity (noise
    # included) of walkersim's plant, which itself stalls on a busy machine; the braking
    # ramp's own bound is tests/cycle/test_control_cycle.cpp's (AnOperatorStopBrakes...).
    return result



# A stall no process row can cause: walkerd's loop runs at SCHED_FIFO 80 above its control,
# reload and telemetry threads, so only the machine (the VM's vCPU held) wakes it this late.
MACHINE_STALL_US = 50_000


def left_track(rig, s, what):
    """The error for a process row whose walker left TRACK: Disturbed (run the row again) when
    the machine stalled — an overrun streak, walkersim's own overruns, or the loop woken later
    than any of the row's threads could make it — else the row's failure."""
    rig.stop()
    late = s["loop"]["lateness"]["max_us"]
    if (s["latched_fault"] == "deadline overrun streak" or rig.sim_overruns() > 0
            or late >= MACHINE_STALL_US):
        return Disturbed(f"{s['mode']} ({s['latched_fault']}) on a stalling machine "
                         f"(loop woken up to {late / 1000:.1f} ms late, "
                         f"{rig.sim_overruns()} walkersim overruns)")
    return RowFailure(f"mode {s['mode']} ({s['latched_fault']}) {what}")

def learning_file_valid(path, samples):
    """The learning file as src/app/ilc_store.hpp lays it out: magic, version 1, the samples,
    the size they make, and its CRC-32 over every byte before it."""
    import struct
    import zlib
    with open(path, "rb") as f:
        b = f.read()
    if b[:8] != b"WKILC\r\n\x1a" or struct.unpack_from("<II", b, 8) != (1, samples):
        return f"header {b[:16]!r}"
    if len(b) != 32 + 24 * samples + 27 * 8 + 4:
        return f"{len(b)} bytes for {samples} samples"
    if struct.unpack_from("<I", b, len(b) - 4)[0] != zlib.crc32(b[:-4]):
        return "CRC-32 mismatch"
    return ""


def sigterm_released(rig, cv, name):
    """SIGTERM to walkerd: exit 0, every record within the limits, the last one released (stop
    phase released, enable off, zero force). Returns the records and their worst force / step."""
    rig.walkerd.send_signal(signal.SIGTERM)
    rc = rig.walkerd.wait(HANG_GUARD_S)
    if rc != 0:
        raise RowFailure(f"exit {rc}")
    rows = read_csv(rig.telemetry)
    worst_f, worst_step = check_records(rows, cv, name)
    last = rows[-1]
    if last["phase"] != 3 or last["enable"] != 0 or any(last[f"f{i}_cmd"] for i in range(1, 5)):
        raise RowFailure("the last record is not released")
    return rows, worst_f, worst_step


def sigterm_in_mode(rig, name, cv, work):
    """Brings the walker into the row's mode, sends SIGTERM there: exit 0, the walker released
    (the last record at zero force, enable off); in ACTIVE the learning file saved before is
    untouched and valid (the interrupted repetition is abandoned, never half-saved)."""
    wait_for(lambda: (rig.status() or {}).get("health") == "none", "fresh inputs")
    mode = {"sigterm_idle": "IDLE", "sigterm_active": "ACTIVE",
            "sigterm_fall_guard": "FALL_GUARD"}[name]
    before = None
    if name == "sigterm_active":
        learning = os.path.join(work, "learning.ilc")
        rig.ctl("arm")
        rig.ctl("mode", "active")
        wait_for(lambda: "learning saved to" in rig.log(), "the first repetition's learning saved")
        wait_for(lambda: rig.status()["phase"] == "released", "the first repetition's stop")
        rig.ctl("arm")
        rig.ctl("mode", "active")
        start = rig.status()["loop"]["cycles"]
        s = wait_for(lambda: (lambda s: s if s["loop"]["cycles"] >= start + cv["rate_hz"]
                              else None)(rig.status()), "a second in the next repetition")
        with open(learning, "rb") as f:
            before = f.read()
    elif name == "sigterm_fall_guard":
        rig.into_track(int(cv["rate_hz"]))
        s = wait_for(lambda: (lambda s: s if s["mode"] != "TRACK" else None)(rig.status()),
                     "the patient's fatigue to end TRACK")
    else:
        s = rig.status()
    if s["mode"] != mode:
        raise left_track(rig, s, f"instead of {mode}")
    rows, worst_f, worst_step = sigterm_released(rig, cv, name)
    code = {"IDLE": 0, "ACTIVE": 3, "FALL_GUARD": 2}[mode]
    if not any(r["mode"] == code for r in rows):
        raise RowFailure(f"no {mode} record")
    counter = f"exit 0 from {mode}"
    if before is not None:
        learning = os.path.join(work, "learning.ilc")
        with open(learning, "rb") as f:
            after = f.read()
        samples = int(round(3.0 * cv["rate_hz"]))
        problem = learning_file_valid(learning, samples)
        if after != before or problem or os.path.exists(learning + ".tmp"):
            raise RowFailure(f"the learning file changed or is not valid: {problem}")
        counter = f"learning file {len(after)} bytes unchanged, CRC valid"
    return dict(mode=f"{mode}: released, exit 0", counter=counter, max_force=worst_f,
                max_step=worst_step)


def run_process_row(row, bin_dir, cfg, work, cv):
    """The process rows: signals, a bad reload, the telemetry on a full disk, a control flood."""
    name = row["name"]
    if name == "sighup_bad_config":  # a copy of the configuration, to spoil it
        conf = os.path.join(work, "walkerd.toml")
        shutil.copy(cfg, conf)
        model = os.path.join(os.path.dirname(os.path.abspath(cfg)), "fall_model.bin")
        rig = Rig(bin_dir, conf, work, model=model)
    elif name == "telemetry_full":
        rig = Rig(bin_dir, cfg, work, start=False)
        rig.start_walkerd(file_size_limit=FULL_AT)
    elif name == "sigterm_active":  # 3 s repetitions, learned into a file of the row's own
        learning = os.path.join(work, "learning.ilc")
        rig = Rig(bin_dir, cfg, work, walkerd_sets=[f'active.learning_file="{learning}"',
                                                     "active.repetition_s=3.0"])
    elif name == "sigterm_fall_guard":  # the patient's legs give out 12 s into walksim's run
        rig = Rig(bin_dir, cfg, work, sim_sets=[
            "sim.incoordination.enabled=true", "sim.incoordination.earliest_s=12.0",
            "sim.incoordination.latest_s=12.0", "sim.incoordination.stumble_probability=0.0"])
    else:
        rig = Rig(bin_dir, cfg, work)
    result = {"reaction": None, "max_force": None, "max_step": None}
    try:
        if name == "sigterm_track":
            rig.into_track(int(cv["rate_hz"]))
            rows, worst_f, worst_step = sigterm_released(rig, cv, name)
            if not any(r["mode"] == 0 and r["phase"] == 1 for r in rows):
                raise RowFailure("no braking before the release")
            result.update(mode="IDLE released, exit 0", counter="log: SIGTERM: stopping the walker",
                          max_force=worst_f, max_step=worst_step)
            if "SIGTERM: stopping the walker" not in rig.log():
                raise RowFailure("the stop is not logged")
        elif name in ("sigterm_idle", "sigterm_active", "sigterm_fall_guard"):
            result.update(sigterm_in_mode(rig, name, cv, work))
        elif name == "sigterm_safe_stop":
            rig.into_track(int(cv["rate_hz"]))
            rig.inject("udp_mute@0+0.5=pose")
            wait_for(lambda: (rig.status() or {}).get("mode") == "SAFE_STOP", "SAFE_STOP")
            rig.walkerd.send_signal(signal.SIGTERM)
            rc = rig.walkerd.wait(HANG_GUARD_S)
            if rc != 0:
                raise RowFailure(f"exit {rc}")
            rows = read_csv(rig.telemetry)
            worst_f, worst_step = check_records(rows, cv, name)
            last = rows[-1]
            if last["phase"] != 3 or last["enable"] != 0:
                raise RowFailure("the last record is not released")
            result.update(mode="released, exit 0", counter="exit status 0", max_force=worst_f,
                          max_step=worst_step)
        elif name == "sigkill_restart":
            rig.into_track(int(cv["rate_hz"]))
            cycles = rig.status()["loop"]["cycles"]
            killed_at = time.monotonic()  # CLOCK_MONOTONIC: the clock of the records' t_s
            rig.walkerd.send_signal(signal.SIGKILL)
            rig.walkerd.wait(HANG_GUARD_S)
            first = read_csv(rig.telemetry)  # every record written before the kill is readable
            if not first:
                raise RowFailure("the killed daemon's telemetry is empty")
            check_records(first, cv, name)
            # The flight recorder: the loop's own ring in a shared file mapping, read back after
            # the kill — every cycle up to the kill, none missing.
            flight_csv = os.path.join(work, "flight.csv")
            r = subprocess.run([os.path.join(bin_dir, "walkerctl"), "telemetry",
                                os.path.join(work, "flight.wfr"), "-o", flight_csv],
                               capture_output=True, text=True, timeout=60)
            if r.returncode != 0:
                raise RowFailure(f"walkerctl telemetry flight.wfr: {r.stderr.strip()}")
            flight = read_csv(flight_csv)
            period = 1.0 / cv["rate_hz"]
            # None missing, counted: the ring's slots carry the cycle's number, and the reader
            # says which cycles it holds. (A gap in t_s is a deadline the loop skipped after a
            # stall of this machine — not a lost record, and not this row's question.)
            m = re.search(r"(\d+) records \(cycles (\d+) to (\d+)\)", r.stderr)
            if not m or int(m.group(1)) != int(m.group(3)) - int(m.group(2)) + 1:
                raise RowFailure(f"flight recorder: cycles missing: {r.stderr.strip()}")
            if int(m.group(1)) != len(flight):
                raise RowFailure(f"flight recorder: {len(flight)} rows, {m.group(1)} records")
            skipped = sum(1 for a, b in zip(flight, flight[1:]) if b["t_s"] - a["t_s"] > 1.5 * period)
            last_gap_ms = (killed_at - flight[-1]["t_s"]) * 1e3
            # As systemd's Restart= does: the same command line, the same devices and socket.
            rig.start_walkerd(telemetry=os.path.join(work, "telemetry2.csv"))
            wait_for(lambda: (rig.status() or {}).get("health") == "none", "fresh inputs again")
            s = rig.status()
            if s["mode"] != "IDLE" or s["armed"]:
                raise RowFailure(f"restarted in {s['mode']}, armed {s['armed']}")
            result.update(mode="restarted IDLE, disarmed",
                          counter=f"flight recorder: {len(flight)} records, none missing, the "
                                  f"last {last_gap_ms:.1f} ms before the kill, {skipped} skipped "
                                  f"deadlines (telemetry file: {len(first)} of ≥ {cycles})",
                          max_force=max(abs(r[f"f{i}_cmd"]) for r in first for i in range(1, 5)),
                          max_step=None)
        elif name == "sighup_bad_config":
            rig.into_track(int(cv["rate_hz"]))
            with open(conf, "a") as f:
                f.write("\n[nonsense]\nkey = 1\n")
            rig.walkerd.send_signal(signal.SIGHUP)
            wait_for(lambda: "SIGHUP: reload refused" in rig.log(), "the refused reload")
            s = rig.status()
            if s["mode"] != "TRACK":
                raise left_track(rig, s, "after the refused reload")
            result.update(mode="TRACK kept", counter="log: SIGHUP: reload refused")
        elif name == "telemetry_full":
            rig.into_track(int(cv["rate_hz"]))
            full = wait_for(lambda: (lambda s: s if s.get("telemetry", {}).get("records_lost", 0) > 0
                                     else None)(rig.status()), "the telemetry's disk to fill")
            more = full["loop"]["cycles"] + int(cv["rate_hz"])
            s = wait_for(lambda: (lambda s: s if s["loop"]["cycles"] >= more else None)(rig.status()),
                         "a second with the disk full")
            if s["mode"] != "TRACK":
                raise left_track(rig, s, "with the telemetry's disk full")
            rig.walkerd.send_signal(signal.SIGTERM)
            rc = rig.walkerd.wait(HANG_GUARD_S)
            log = rig.log()
            if rc == 0 or "telemetry records could not be written" not in log:
                raise RowFailure(f"exit {rc} without naming the lost records: {log[-500:]}")
            rows = read_csv(rig.telemetry)  # what was written before the disk filled
            if os.path.getsize(rig.telemetry) > FULL_AT or not rows:
                raise RowFailure("the telemetry file is not what fitted")
            worst_f, worst_step = check_records(rows, cv, name, s["loop"]["skipped_deadlines"])
            result.update(mode=f"TRACK kept; SIGTERM: released, exit {rc} naming the loss",
                          counter=f"telemetry.records_lost {s['telemetry']['records_lost']} "
                                  f"(written {s['telemetry']['records_written']}, all readable)",
                          max_force=worst_f, max_step=worst_step)
        elif name == "control_flood":
            rig.into_track(int(cv["rate_hz"]))
            before = rig.status()
            flood_control_socket(rig.sock, pipelined=50000, hold_s=0.3)
            after = wait_for(lambda: (lambda s: s if s["loop"]["cycles"] > before["loop"]["cycles"]
                                      + cv["rate_hz"] else None)(rig.status()), "cycles after the flood")
            # Overruns are reported, not judged: a shared machine stalls processes by itself.
            if after["mode"] != "TRACK":
                raise left_track(rig, after, f"after the flood ({after['loop']})")
            cs, cs0 = after.get("control_socket", {}), before.get("control_socket", {})
            closed = sum(v - cs0.get(k, 0) for k, v in cs.items() if k.startswith("closed"))
            if closed < 2:
                raise RowFailure(f"the bad clients were not closed and counted: {cs}")
            result.update(mode=f"TRACK kept, overruns {before['loop']['overruns']} → "
                               f"{after['loop']['overruns']}",
                          counter="control_socket: " + ", ".join(
                              f"{k} +{v - cs0.get(k, 0)}" for k, v in cs.items()
                              if k.startswith("closed")))
        else:
            raise RowFailure(f"unknown process row {name}")
        if name in ("sighup_bad_config", "control_flood", "sigkill_restart"):
            rig.alive("at the end")
    finally:
        rc = rig.stop()
    if name in ("sighup_bad_config", "control_flood", "sigkill_restart") and rc != 0:
        raise RowFailure(f"walkerd exit {rc}")
    if result["max_force"] is None:  # the rows that did not look at the telemetry yet
        worst_f, worst_step = check_records(read_csv(rig.telemetry), cv, name)
        result.update(max_force=worst_f, max_step=worst_step)
    return result


# Faults walkerd injects into itself (`walkerctl inject`, daemon.fault_injection = true): the
# QP failing for `cycles` solves, the loop computing past its period for `cycles` cycles. The
# streak is the supervisor's count (supervisor.solver_failure_streak, loop.overrun_streak):
# fewer keep TRACK, as many stop the walker.
INJECTED_ROWS = [
    dict(name="qp_failure_1", input="MPC (injected)", what="QP fails 1 cycle", inject="qp-failure",
         cycles=1, expect="track", counter="loop.solver_failures"),
    dict(name="qp_failure_3", input="MPC (injected)", what="QP fails 3 cycles (the streak)",
         inject="qp-failure", cycles=3, expect="safe_stop", counter="loop.solver_failures"),
    dict(name="qp_failure_30", input="MPC (injected)", what="QP fails 30 cycles",
         inject="qp-failure", cycles=30, expect="safe_stop", counter="loop.solver_failures"),
    dict(name="overrun_3", input="loop (injected)", what="3 cycles computing past the period",
         inject="overrun", cycles=3, expect="track", counter="loop.overruns"),
    dict(name="overrun_5", input="loop (injected)", what="5 cycles computing past the period",
         inject="overrun", cycles=5, expect="safe_stop", counter="loop.overruns"),
]
SOLVER_FAILED = 2  # control::ControlStatus::kSolverFailed


def run_injection_row(row, bin_dir, cfg, work, cv):
    """TRACK, `walkerctl inject KIND N`; the cycle that took it is the reply's t_s. Detection: the
    cycle of the streak's last fault (a QP failure, an overrun), which the supervisor judges at
    the next cycle."""
    qp = row["inject"] == "qp-failure"
    streak = cv["supervisor"]["solver_failure_streak"] if qp else cv["overrun_streak"]
    rig = Rig(bin_dir, cfg, work, walkerd_sets=["daemon.fault_injection=true"])
    try:
        rig.into_track(int(cv["rate_hz"]))
        before = rig.status()
        if before["mode"] != "TRACK":
            raise Disturbed(f"not tracking before the fault: {before['mode']}")
        reply = json.loads(rig.ctl("inject", row["inject"], str(row["cycles"]), "--json").stdout)
        t_inj = reply["t_s"]
        end = before["loop"]["cycles"] + int(3 * cv["rate_hz"])
        if row["expect"] == "safe_stop":
            wait_for(lambda: (rig.status() or {}).get("mode") == "SAFE_STOP", "SAFE_STOP")
            wait_for(lambda: rig.status()["phase"] == "released", "the forces released")
        else:
            wait_for(lambda: (rig.status() or {})["loop"]["cycles"] >= end, "3 s after the fault")
        after = rig.status()
        rig.alive("after the fault")
    finally:
        rc = rig.stop()
    if rc != 0:
        raise RowFailure(f"walkerd exit {rc} after SIGTERM: {rig.log()[-2000:]}")
    rows = read_csv(rig.telemetry)
    check_records([r for r in rows if r["t_s"] <= after["t_s"]], cv, row["name"],
                  after["loop"]["skipped_deadlines"])
    worst_f, worst_step = check_records(rows, cv, row["name"])
    k_inj = next((k for k, r in enumerate(rows) if abs(r["t_s"] - t_inj) < 1e-6), None)
    if k_inj is None:
        raise RowFailure(f"no telemetry record at the injection's cycle t {t_inj}")
    was, moved = get(before, row["counter"]), get(after, row["counter"])
    injected = get(after, "fault_injection." + ("qp_failures" if qp else "overruns"))
    if injected != row["cycles"] or moved - was < row["cycles"]:
        raise RowFailure(f"{row['counter']} {was} -> {moved}, injected {injected}")
    if qp:  # exactly the injected cycles report the failed solve, from the injection's on
        failed = [k for k in range(k_inj, len(rows)) if rows[k]["control_status"] == SOLVER_FAILED]
        if failed != list(range(k_inj, k_inj + row["cycles"])):
            raise RowFailure(f"control_status 2 in records {failed[:40]}, expected from {k_inj} "
                             f"for {row['cycles']}")
    result = dict(counter=f"{row['counter']} {was} → {moved}", max_force=worst_f,
                  max_step=worst_step)
    stops = [k for k in range(k_inj, len(rows)) if rows[k]["mode"] == SAFE_STOP]
    if row["expect"] == "track":
        if stops and (after["loop"]["overruns"] - before["loop"]["overruns"] > row["cycles"]
                      or rig.sim_overruns() > 0):
            raise Disturbed("an overrun streak of the machine's own joined the injected one")
        if stops or any(r["mode"] != TRACK for r in rows[k_inj:] if r["t_s"] <= after["t_s"]):
            raise RowFailure(f"left TRACK (latched {after['latched_fault']})")
        result.update(mode="TRACK kept", reaction=None)
        return result
    if not stops:
        raise RowFailure("no SAFE_STOP in the telemetry")
    k_stop, k_det = stops[0], k_inj + streak - 1
    expected = "solver failure streak" if qp else "deadline overrun streak"
    if after["latched_fault"] != expected:
        if qp and after["latched_fault"] == "deadline overrun streak":
            raise Disturbed("an overrun streak stopped the walker")
        raise RowFailure(f"SAFE_STOP latched {after['latched_fault']}, expected {expected}")
    if not 0 <= k_stop - k_det <= 3:
        raise RowFailure(f"SAFE_STOP {k_stop - k_det} cycles from the detection instant")
    if qp:  # a failed solve while braking ramps the forces down, never holds them
        for k in range(k_stop, len(rows)):
            if rows[k]["control_status"] == SOLVER_FAILED and k > 0 and any(
                    abs(rows[k][f"f{w}_cmd"]) > abs(rows[k - 1][f"f{w}_cmd"]) + 1e-9
                    for w in range(1, 5)):
                raise RowFailure(f"a force grew while braking on a failed solve at t {rows[k]['t_s']}")
    result.update(mode=f"SAFE_STOP ({after['latched_fault']})", reaction=k_stop - k_det,
                  reaction_ms=(rows[k_stop]["t_s"] - rows[k_det]["t_s"]) * 1e3,
                  detection=f"{streak} {'failed solves' if qp else 'overruns'} in a row "
                            f"(injection + {streak - 1} cycles)",
                  decel=peak_decel(rows, k_stop, cv["rate_hz"]))
    return result


PROCESS_ROWS = [
    dict(name="sigterm_track", input="process", what="SIGTERM in TRACK"),
    dict(name="sigterm_safe_stop", input="process", what="SIGTERM in SAFE_STOP"),
    dict(name="sigterm_idle", input="process", what="SIGTERM in IDLE"),
    dict(name="sigterm_active", input="process", what="SIGTERM in ACTIVE (learning file kept)"),
    dict(name="sigterm_fall_guard", input="process",
         what="SIGTERM in FALL_GUARD (walkersim's patient tires at 12 s)"),
    dict(name="sigkill_restart", input="process", what="SIGKILL in TRACK, restart"),
    dict(name="sighup_bad_config", input="process", what="SIGHUP with a bad file"),
    dict(name="telemetry_full", input="process", what="telemetry disk full (file-size limit)"),
    dict(name="control_flood", input="process", what="control socket flooded (3 x 350 kB)"),
]


def run_row(row, bin_dir, cfg, keep=None):
    """Runs the row, again (ATTEMPTS in all) while the machine disturbed it; the result says
    how many runs it took."""
    cv = config_values(cfg)
    for attempt in range(1, ATTEMPTS + 1):
        work = keep or tempfile.mkdtemp(prefix=f"walker_fm_{row['name']}_")
        os.makedirs(work, exist_ok=True)
        try:
            run = run_process_row if row in PROCESS_ROWS else \
                run_injection_row if row in INJECTED_ROWS else run_fault_row
            result = run(row, bin_dir, cfg, work, cv)
            result["runs"] = attempt
            return result
        except Disturbed as e:
            print(f"{row['name']}: run {attempt} disturbed by the machine: {e}", flush=True)
            if attempt == ATTEMPTS:
                raise RowFailure(f"disturbed in all {ATTEMPTS} runs, last: {e}")
        finally:
            if keep is None:
                shutil.rmtree(work, ignore_errors=True)


def fmt(v, spec):
    return "—" if v is None else format(v, spec)


def auth_section(auth):
    """docs/fault_matrix.md's part for tools/udp_auth_figures.py's figures."""
    if auth is None:
        return []
    if "error" in auth:
        return ["## UDP authentication under attack", "", f"**FAIL**: {auth['error']}", ""]
    lines = ["## UDP authentication under attack", "",
             "`tools/udp_auth_figures.py` (run by `make fault-matrix`): walkerd with",
             "`hal.udp.hmac_key_file` set, in TRACK on walkersim's signed datagrams (relayed by",
             "the tool, which keeps them to replay). Each attack is paced at "
             f"{auth['rate']:.0f}/s and never more than 100 datagrams ahead of what walkerd has",
             "counted, so that the kernel drops none even when the machine stalls walkerd;",
             "`rejected` is the growth of the named `inputs.udp.rejected_by` counters of",
             "`walkerctl status`.", "",
             "| attack | sent | received | rejected (counted as) | accepted meanwhile (genuine forwarded) |",
             "|---|---|---|---|---|"]
    for n in ("spoofed", "unauthenticated", "replayed"):
        a = auth[n]
        by = ", ".join(f"{k} {v}" for k, v in a["by"].items())
        lines.append(f"| {n} | {a['sent']} | {a['received']} | {a['rejected']} "
                     f"({100.0 * a['rejected'] / a['sent']:.1f} %: {by}) | "
                     f"{a['accepted']} ({a['genuine_forwarded']}) |")
    fl = auth["flood"]
    uw = ", ".join(f"{w['p99_us']:.0f}" for w in auth["unloaded_windows"].values())
    fw = ", ".join(f"{w['p99_us']:.0f}" for w in auth["flood_windows"].values())
    lines += ["",
              f"Flood: {fl['sent']} unauthenticated datagrams in {fl['seconds']:.1f} s "
              f"({fl['rate']:.0f}/s) from one sender. The loop's wake-up lateness p99 "
              "(`loop.lateness_window`, windows of 1000 cycles, the worst window of each phase):",
              "",
              "| phase | windows' p99 (µs) | p99 (µs) |", "|---|---|---|",
              f"| before the flood | {uw} | {auth['unloaded_p99_us']:.0f} |",
              f"| during the flood | {fw} | {auth['flood_p99_us']:.0f} |", "",
              f"Ratio {auth['ratio']:.2f} (acceptance: ≤ 1.5); overruns {auth['overruns']} in the "
              "whole run.", "",
              "The flood is of unauthenticated datagrams from the relay's own address (so they "
              "share the sensors' socket: this rig names no hal.udp.camera / hal.udp.ir). Mode "
              f"after it: **{auth['mode_after_flood']}**, latched: {auth['latched']}. Since issue "
              "22 the datagrams are read by walkerd's receiver thread, not the loop "
              "(docs/daemon.md, \"The network off the loop\"), and a refused datagram that is "
              "not the sensor's own is an attack counter, never the checksum-error storm: the "
              "spoofed ones (a bad tag) no longer stop the walker. The figures of a flood from "
              "another address and from the camera's own, 50 000 and 200 000/s with the sensors "
              "named: docs/results.md, \"Issue 22\" (tools/udp_flood_figures.py).", "",
              "The replays were "
              "captured datagrams older than the anti-replay window, hence `out_of_order` (too "
              "old); a replay within the window is `replayed` (row pose_replayed).",
              ""]
    return lines


def write_doc(path, results, command, auth=None):
    lines = [
        "# The fault-injection matrix: walkerd against walkersim",
        "",
        "Generated by `make fault-matrix` (`" + command + "`) on the project's 2-core Debian 12",
        "KVM guest (shared with other work while it ran); do not edit by hand.",
        "Each row is also a ctest test (`fault_matrix_<row>`). walkerd runs its real devices:",
        "the IMU and SLCAN adapter are walkersim's pseudo-terminals, the speed and pose",
        "datagrams UDP loopback; walkersim injects each fault on the wire at a known instant",
        "(`--fault-stdin`, logged on CLOCK_MONOTONIC, the clock of walkerd's telemetry).",
        "",
        "Detection instant: for an input that stops arriving, the first cycle whose age passes",
        "its `supervisor.*_timeout_s` (the earliest a correct daemon can know); for a fault that",
        "arrives, the first cycle after the injection; for an error storm, the cycle by which",
        "`supervisor.crc_storm_errors` errors can have arrived at the injected rate. Reaction:",
        "cycles (and ms on the loop clock) from there to the first SAFE_STOP record. Every row",
        "checks every cycle's forces (|f| ≤ `limits.max_force_n`, steps ≤ `limits.max_rate_nps`",
        "per cycle), one telemetry record per cycle, walkerd alive and exiting 0 on SIGTERM, and",
        "the named counter of `walkerctl status` moving. Peak deceleration: the measured speed's",
        "largest drop over 0.2 s while braking (`stop.decel_mps2` = 0.5 m/s²), reported, not",
        "judged: it is the camera's velocity, noise included, of walkersim's plant, which itself",
        "stalls on a busy machine. Runs: a run that the machine disturbed before the fault (an",
        "overrun streak, the drives' watchdog tripped by a stalled process, a walkersim stall; in a",
        "process row, the SCHED_FIFO loop woken 50 ms late or more, which none of the row's threads",
        "can cause) says nothing about the row and is run again, at most 3 times; the column counts",
        "them.",
        "",
        "| row | input | fault | expected | result | reaction (cycles / ms) | detection | peak decel (m/s²) | max \\|f\\| (N) | max step (N) | counter | runs |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row, res, err in results:
        expected = row.get("expect", "process")
        if err:
            lines.append(f"| {row['name']} | {row['input']} | {row['what']} | {expected} | "
                         f"**FAIL**: {err} | | | | | | | |")
            continue
        reaction = "—" if res.get("reaction") is None else \
            f"{res['reaction']} / {res['reaction_ms']:.0f}"
        lines.append(
            f"| {row['name']} | {row['input']} | {row['what']} | {expected} | {res['mode']} | "
            f"{reaction} | {res.get('detection', '—')} | {fmt(res.get('decel'), '.2f')} | "
            f"{fmt(res.get('max_force'), '.1f')} | {fmt(res.get('max_step'), '.2f')} | "
            f"{res.get('counter', '')} | {res.get('runs', 1)} |")
    lines += [
        "",
        "## What the matrix does not cover, and why",
        "",
        "- NaN / Inf in IMU packets: WitMotion carries int16 values, there is no NaN on that",
        "  wire; the decoder's range is the sensor's full scale. (NaN in datagrams: rows",
        "  pose_nan and speed_nan — refused by the decoder, counted, then the input's timeout.)",
        "- Bus-off and error-passive are SLCAN-only rows: Lawicel's F flags have error-passive",
        "  but no bus-off bit, so walkersim's bus-off is an adapter that refuses every frame",
        "  (BEL) and receives none — walkerd sees the error storm and a silent bus. SocketCAN's",
        "  own error-passive / bus-off frames are covered by tests/hal/test_socketcan.cpp on",
        "  vcan; the qemu guest (tests/vm) was not used for these rows.",
        "- The QP and overrun rows (issue 22) are walkerd's own fault injection (`walkerctl inject`,",
        "  `daemon.fault_injection = true`; docs/daemon.md, \"Fault injection\"): there is no wire that",
        "  makes a QP fail. Their detection instant is the cycle that completes the supervisor's",
        "  streak (`supervisor.solver_failure_streak` = 3, `loop.overrun_streak` = 5), judged at the",
        "  next cycle: reaction 1. With a streak of 3, the 3-cycle QP row stops, as documented.",
        "- can_freeze's detection is recomputed from the telemetry by the runner's own copy of the",
        "  inverse kinematics (`rim_speeds`): the wheels' reported speeds against B(θ)ᵀK(θ)ξ of the",
        "  camera's velocity, beyond `plausibility.drive_tolerance_mps` for longer than",
        "  `drive_disagreement_s`. It takes the walker's own motion to make a frozen value wrong (the",
        "  detection column says how long after the injection).",
        "- Spoofed, replayed and unauthenticated datagrams in bulk and the 50 000/s flood:",
        "  the section below (tools/udp_auth_figures.py).",
        "",
    ]
    lines += auth_section(auth)
    with open(path, "w") as f:
        f.write("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--config", required=True)
    ap.add_argument("--row", help="run one row (its name); default: all")
    ap.add_argument("--doc", help="write the table here (all rows)")
    ap.add_argument("--keep", help="keep the row's files in this folder")
    ap.add_argument("--list", action="store_true", help="print the row names")
    ap.add_argument("--auth-json", help="also run tools/udp_auth_figures.py (its figures here)")
    a = ap.parse_args()
    rows = ROWS + INJECTED_ROWS + PROCESS_ROWS
    if a.list:
        print("\n".join(r["name"] for r in rows))
        return 0
    if a.row:
        sel = [r for r in rows if r["name"] == a.row]
        if not sel:
            print(f"unknown row {a.row}; rows: {', '.join(r['name'] for r in rows)}")
            return 2
        rows = sel
    results = []
    for row in rows:
        try:
            res = run_row(row, a.bin, a.config, a.keep)
            results.append((row, res, None))
            print(f"{row['name']}: ok {json.dumps(res, default=str)}", flush=True)
        except RowFailure as e:
            results.append((row, None, str(e)))
            print(f"{row['name']}: FAIL: {e}", flush=True)
    auth = None
    if a.auth_json:
        import udp_auth_figures
        try:
            auth = udp_auth_figures.run(argparse.Namespace(
                bin=a.bin, config=a.config, count=10000, rate=1000.0, flood_rate=50000.0,
                windows=2))
            auth["ok"] = udp_auth_figures.judge(auth, 50000.0)
        except RowFailure as e:
            auth = {"error": str(e), "ok": False}
        with open(a.auth_json, "w") as f:
            json.dump(auth, f, indent=2)
        print(f"udp auth: {json.dumps(auth)}", flush=True)
    if a.doc:
        write_doc(a.doc, results, " ".join(["tools/fault_matrix.py"] + sys.argv[1:]), auth)
    ok = all(err is None for _, _, err in results) and (auth is None or auth["ok"])
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
