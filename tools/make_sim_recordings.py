#!/usr/bin/python3
"""MCAP recordings made by `walkerd --sim` playing SisFall trials as the chest IMU, with the
therapist's marks — what `tools/train_fall.py --recordings` learns from (issue 23; docs/
fall_predictor.md, "Retraining on the walkers' own recordings").

    /usr/bin/python3 tools/make_sim_recordings.py build/sim-recordings [--trials 20]
        [--walkerd build/bin/walkerd --walkerctl build/bin/walkerctl] [--data ../shared/data/sisfall]

Per recording, one SisFall trial of one subject:

    walkerd --config CONFIG --sim --fast --duration S --telemetry OUT_DIR/NAME.mcap
            --control-socket OUT_DIR/NAME.sock
            --set sim.playback.data="SISFALL" --set sim.playback.subject="SA04"
            --set sim.playback.activity="F05" --set sim.playback.trial=2
            --set sim.playback.walk_s=WALK
            --set daemon.recording.walker_id="…" --set daemon.recording.patient_id="SA04"
            --set fall.axis_map=… --set fall.mount_rpy_rad=…

(a build with `sim.recorded_trial` / `sim.recorded_walk_s` / `recording.*` instead — the first
form of the contract — gets those, with the trial's .txt and the subject's walking trial written
under OUT_DIR/sisfall/SUBJECT/; `walkerctl config defaults` says which)
plays `WALK` s of the subject's walking, then the trial (docs/simulator.md, "Recorded
patients"), for S = WALK + the trial + 2 s; while it runs

    walkerctl mark fall --at T --socket OUT_DIR/NAME.sock      (a fall trial, F*)
    walkerctl mark no-fall --at T --socket …                   (an activity, D*; every other
                                                                one is left without a mark)

with T on the recording's clock: for a fall WALK + the fall's onset (the Python twin of
recordedOnsetIndex, src/app/recorded_trials.cpp: the end of the last 0.1 s still carried by the
legs before impact, 0.5–1 s before it), for an activity the middle of the trial. The patient id
is the SisFall subject's, so each recording falls in that subject's split; the default subjects
are training and validation subjects of the fall model, falls and activities of each. The
recordings alternate the IMU mounting (the walker's configuration, recorded as the
`imu_mounting` metadata) so that the reader's rotation is exercised. Afterwards each recording
is read back (tools/fall/mcap.py) and checked for its IMU samples and its mark; a summary goes
to OUT_DIR/recordings.json.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import json
import os
import shutil
import socket
import subprocess
import sys
import tarfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
from fall import mcap, sisfall  # noqa: E402

# Training and validation subjects of the fall model (tools/fall/dataset.py); the SE subjects
# did no falls.
DEFAULT_SUBJECTS = "SA01,SA04,SA06,SA08,SA10,SA13,SE03,SE02"  # training and validation in turn
# (axis_map, mount_rpy_rad): the walker's IMU as mounted, one per recording in turn.
MOUNTINGS = [("x y z", [0.0, 0.0, 0.0]), ("y -x z", [0.05, -0.1, 0.2]),
             ("z -x -y", [0.0, 0.0, 0.0])]
WALKER_ID = "sim-walker-1"
TAIL_S = 2.0

# recordedOnsetIndex's constants (src/app/recorded_trials.cpp).
QUIET_SAMPLES = sisfall.RATE_HZ // 10
LOW_PASS_HALF = sisfall.RATE_HZ // 20
BAND_G = 0.25
RATE_RPS = 0.75
MAX_FALL = sisfall.RATE_HZ
MIN_FALL = sisfall.RATE_HZ // 2


def onset_index(counts: np.ndarray) -> int:
    """recordedOnsetIndex: backwards from the impact, the first 0.1 s whose centred 0.1 s
    averages of |acc| are within 1 g ± 0.25 and of |ω| below 0.75 rad/s ends the carried
    stance; the onset is the sample after it, clamped to 0.5–1 s before impact."""
    n = len(counts)
    impact = sisfall.impact_index(counts)
    c = counts.astype(np.float64)
    acc = np.concatenate([[0.0], np.cumsum(np.sqrt((c[:, 0:3] ** 2).sum(axis=1)) *
                                           sisfall.ADXL345_G_PER_COUNT)])
    rate = np.concatenate([[0.0], np.cumsum(np.sqrt((c[:, 3:6] ** 2).sum(axis=1)) *
                                            sisfall.ITG3200_DPS_PER_COUNT * np.pi / 180.0)])

    def carried(i: int) -> bool:
        lo, hi = max(0, i - LOW_PASS_HALF), min(n - 1, i + LOW_PASS_HALF)
        k = hi - lo + 1
        return abs((acc[hi + 1] - acc[lo]) / k - 1.0) <= BAND_G and \
            (rate[hi + 1] - rate[lo]) / k < RATE_RPS

    onset = impact - MAX_FALL
    run = 0
    end = 0
    for i in range(impact - 1, -1, -1):
        if not carried(i):
            run = 0
            continue
        if run == 0:
            end = i
        run += 1
        if run >= QUIET_SAMPLES:
            onset = end + 1
            break
    return int(min(max(onset, impact - MAX_FALL), impact - MIN_FALL))


def subject_trials(data: str, subject: str, notes) -> list:
    """The subject's trials (sisfall.py's rules), each with its file's own bytes in `.text`."""
    raw: dict = {}
    archive = os.path.join(data, subject + ".tar.xz")
    if os.path.exists(archive):
        with tarfile.open(archive, "r|xz") as tar:  # one sequential pass, as sisfall.py
            for m in tar:
                if m.isfile():
                    raw[m.name] = tar.extractfile(m).read()
    elif os.path.isdir(os.path.join(data, subject)):
        for name in os.listdir(os.path.join(data, subject)):
            with open(os.path.join(data, subject, name), "rb") as f:
                raw[f"{subject}/{name}"] = f.read()
    else:
        notes(f"{subject}: not under {data}")
    out = []
    for member in sorted(raw):
        t = sisfall._make_trial(member, lambda member=member: raw[member], notes)
        if t is not None:
            t.text = raw[member]
            out.append(t)
    return out


def walking_trial(trials: list) -> "sisfall.Trial | None":
    for act in ("D01", "D02"):
        ts = [t for t in trials if t.activity == act]
        if ts:
            return next((t for t in ts if t.trial == 1), min(ts, key=lambda t: t.trial))
    return None


def choose(data: str, subjects: list[str], n: int, seed: int, notes=print) -> list[dict]:
    """n cases, round robin over the subjects, each subject alternating a fall (young adults
    only: SisFall's elderly did no falls) and an activity other than the walking played before
    it; trials drawn with `seed`."""
    rng = np.random.default_rng(seed)
    per_subject = {}
    for s in subjects:
        trials = subject_trials(data, s, notes)
        walk = walking_trial(trials)
        if walk is None:
            notes(f"{s}: no walking trial (D01, D02): left out")
            continue
        falls = [t for t in trials if t.is_fall]
        acts = [t for t in trials if not t.is_fall and t is not walk]
        rng.shuffle(falls)
        rng.shuffle(acts)
        per_subject[s] = {"walk": walk, "falls": falls, "acts": acts, "next_fall": bool(falls)}
    cases = []
    while len(cases) < n and any(p["falls"] or p["acts"] for p in per_subject.values()):
        for s, p in per_subject.items():
            if len(cases) >= n:
                break
            pool = p["falls"] if (p["next_fall"] and p["falls"]) or not p["acts"] else p["acts"]
            if not pool:
                continue
            t = pool.pop(0)
            p["next_fall"] = not t.is_fall
            cases.append({"subject": s, "trial": t, "walk": p["walk"]})
    return cases


def write_trial_text(trial: "sisfall.Trial", path: str) -> None:
    """The trial's file as SisFall distributes it, byte for byte."""
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(trial.text)


def mark_times(case: dict, walk_s: float) -> tuple[str | None, float | None, float]:
    """(label, at_s, the recording's duration): the fall at WALK + its onset; an activity's
    no-fall mark in its middle, on every other activity (the rest unmarked)."""
    t = case["trial"]
    start = round(walk_s * sisfall.RATE_HZ) / sisfall.RATE_HZ  # llround(walk_s · 200) / 200
    duration = start + len(t.counts) / sisfall.RATE_HZ + TAIL_S
    if t.is_fall:
        return "fall", start + onset_index(t.counts) / sisfall.RATE_HZ, duration
    if case["index"] % 2 == 1:
        return "no-fall", start + 0.5 * len(t.counts) / sisfall.RATE_HZ, duration
    return None, None, duration


def _socket_ready(path: str) -> bool:
    if not os.path.exists(path):
        return False
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        s.connect(path)
        return True
    except OSError:
        return False
    finally:
        s.close()


def run_case(case: dict, args, out_dir: str) -> dict:
    t = case["trial"]
    name = f"{case['index']:02d}_{t.subject}_{t.activity}_R{t.trial:02d}"
    trial_txt = os.path.join(out_dir, "sisfall", t.subject, t.file)
    if not args.keys["playback"]:
        write_trial_text(t, trial_txt)
        write_trial_text(case["walk"], os.path.join(out_dir, "sisfall", t.subject,
                                                    case["walk"].file))
    label, at_s, duration = mark_times(case, args.walk_s)
    axis_map, rpy = MOUNTINGS[case["index"] % len(MOUNTINGS)]
    rec = os.path.join(out_dir, name + ".mcap")
    sock = os.path.join(out_dir, name + ".sock")
    log_path = os.path.join(out_dir, name + ".log")
    for p in (rec, sock):
        if os.path.exists(p):
            os.remove(p)
    if args.keys["playback"]:  # [sim.playback]: the trial by subject, activity and number
        play = [f'sim.playback.data="{os.path.abspath(args.data)}"',
                f'sim.playback.subject="{t.subject}"', f'sim.playback.activity="{t.activity}"',
                f"sim.playback.trial={t.trial}", f"sim.playback.walk_s={args.walk_s}"]
    else:  # sim.recorded_trial: the trial's own .txt
        play = [f'sim.recorded_trial="{os.path.abspath(trial_txt)}"',
                f"sim.recorded_walk_s={args.walk_s}"]
    ids = args.keys["recording"]
    play += [f'{ids}.walker_id="{args.walker_id}"', f'{ids}.patient_id="{t.subject}"']
    cmd = [args.walkerd, "--config", args.config, "--sim", "--duration", f"{duration:.3f}",
           "--telemetry", rec, "--control-socket", sock,
           *[a for kv in play for a in ("--set", kv)],
           "--set", f'fall.axis_map="{axis_map}"',
           "--set", f"fall.mount_rpy_rad=[{', '.join(repr(v) for v in rpy)}]",
           "--set", "supervisor.auto_arm=true", "--set", 'supervisor.start_mode="track"']
    if not args.real_time:
        cmd.insert(cmd.index("--sim") + 1, "--fast")
    res = {"name": name, "file": os.path.basename(rec), "subject": t.subject,
           "trial": t.file, "fall": t.is_fall, "mark": label, "at_s": at_s,
           "duration_s": duration, "axis_map": axis_map, "mount_rpy_rad": rpy,
           "command": cmd}
    with open(log_path, "w") as logf:
        proc = subprocess.Popen(cmd, stdout=logf, stderr=subprocess.STDOUT)
        marked = label is None
        mark_out = ""
        while proc.poll() is None and not marked:
            if _socket_ready(sock):
                r = subprocess.run([args.walkerctl, "mark", label, "--at", f"{at_s:.6f}",
                                    "--socket", sock], capture_output=True, text=True, timeout=30)
                mark_out = (r.stdout + r.stderr).strip()
                marked = r.returncode == 0
                if not marked:
                    time.sleep(0.05)
            else:
                time.sleep(0.01)
        try:
            rc = proc.wait(timeout=max(120.0, 3 * duration))
        except subprocess.TimeoutExpired:
            proc.kill()
            rc = proc.wait()
    res["walkerd_rc"] = rc
    res["mark_reply"] = mark_out
    problems: list[str] = []
    if rc != 0:
        problems.append(f"walkerd exited {rc} (see {log_path})")
    try:
        f = mcap.read(rec, topics={"/walker/imu", "/walker/marks"})
        res["imu_samples"] = len(f.topic("/walker/imu"))
        played = f.metadata.get("sim_playback", {})
        if t.is_fall and "onset_s" in played:  # walkerd's own onset beside this twin's
            res["walkerd_onset_s"] = float(played["onset_s"])
            if abs(res["walkerd_onset_s"] - at_s) > 0.003:
                problems.append(f"walkerd's onset {played['onset_s']} s, this script's "
                                f"{at_s:.3f} s")
        marks = [m.data for m in f.topic("/walker/marks")]
        res["marks_recorded"] = marks
        if not res["imu_samples"]:
            problems.append("no /walker/imu samples")
        if label is not None and not any(m.get("label") == label for m in marks):
            problems.append(f"the {label} mark is not in the recording"
                            + (f" (walkerctl: {mark_out})" if mark_out else
                               " (the run ended before the control socket took it)"))
        if not f.complete:
            problems.append(f"not closed ({f.truncated})")
    except (mcap.McapError, OSError) as e:
        problems.append(str(e))
    res["problems"] = problems
    return res


def config_keys(walkerctl: str, config: str) -> dict:
    """Which keys this build has: [sim.playback] (subject, activity, trial) or sim.recorded_trial
    (a .txt), and where the recording's walker and patient ids live."""
    r = subprocess.run([walkerctl, "config", "defaults"], capture_output=True, text=True)
    text = r.stdout
    return {"playback": "[sim.playback]" in text,
            "recording": "daemon.recording" if "[daemon.recording]" in text else "recording"}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out_dir")
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--walkerd", default=os.path.join(ROOT, "build", "bin", "walkerd"))
    ap.add_argument("--walkerctl", default=os.path.join(ROOT, "build", "bin", "walkerctl"))
    ap.add_argument("--config", default=os.path.join(ROOT, "config", "walkerd.toml"))
    ap.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data", "sisfall"))
    ap.add_argument("--subjects", default=DEFAULT_SUBJECTS)
    ap.add_argument("--walk-s", type=float, default=20.0,
                    help="the subject's walking played before the trial (sim.recorded_walk_s)")
    ap.add_argument("--walker-id", default=WALKER_ID)
    ap.add_argument("--seed", type=int, default=1, help="which trials are drawn")
    ap.add_argument("--jobs", type=int, default=2, help="walkerd runs at once")
    ap.add_argument("--real-time", action="store_true", help="without --fast")
    args = ap.parse_args()
    for prog in (args.walkerd, args.walkerctl):
        if not os.access(prog, os.X_OK):
            print(f"make_sim_recordings: {prog} not found (build first)", file=sys.stderr)
            return 2
    args.keys = config_keys(args.walkerctl, args.config)
    out_dir = os.path.abspath(args.out_dir)
    os.makedirs(out_dir, exist_ok=True)
    shutil.rmtree(os.path.join(out_dir, "sisfall"), ignore_errors=True)
    t0 = time.time()
    cases = choose(args.data, args.subjects.split(","), args.trials, args.seed,
                   notes=lambda m: print(f"sisfall: {m}"))
    for i, c in enumerate(cases):
        c["index"] = i
    print(f"make_sim_recordings: {len(cases)} recordings into {out_dir} "
          f"({sum(c['trial'].is_fall for c in cases)} falls)", flush=True)
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
        results = list(ex.map(lambda c: run_case(c, args, out_dir), cases))
    bad = 0
    for r in results:
        mark = f"{r['mark']} at {r['at_s']:.3f} s" if r["mark"] else "no mark"
        status = "ok" if not r["problems"] else "FAILED: " + "; ".join(r["problems"])
        bad += bool(r["problems"])
        print(f"  {r['file']}: {r['trial']}, {r['duration_s']:.1f} s, {mark}, mounting "
              f"\"{r['axis_map']}\" {r['mount_rpy_rad']}, {r.get('imu_samples', 0)} IMU samples: "
              f"{status}")
    with open(os.path.join(out_dir, "recordings.json"), "w") as f:
        json.dump(results, f, indent=1)
    print(f"make_sim_recordings: {len(results) - bad} of {len(results)} recordings ok in "
          f"{time.time() - t0:.0f} s; {os.path.join(out_dir, 'recordings.json')}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
