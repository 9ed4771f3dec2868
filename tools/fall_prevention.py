#!/usr/bin/env python3
"""Issue 12's measurements: every figure of docs/fall_prevention.md's results, from
`walkerctl scenario ... --json` runs, into one Markdown file (make fall-eval).

  triggers   each fall-trigger source alone and combined (pacing off: the trigger alone),
             incoordination and normal runs on the TUNING seeds (the choice is made here)
  guard      what FALL_GUARD follows (psr, persistence, blend, decel), tuning seeds
  guard-fresh  the same alternatives reported on fresh seeds
  accept     the shipped configuration on FRESH seeds: incoordination 200 runs against the
             tracking-only and the plain MPC baselines, normal 200 runs, and the recorded
             SisFall trials of the validation and the test subjects, each split on its own —
             with both risk tiers (issue 21)
  caution    what CAUTION buys on the recorded falls: the validation subjects with CAUTION's
             easing off (caution.lstm = false) beside the shipped configuration
  walking    false FALL_GUARD and CAUTION per hour of real walking: every walking and jogging
             trial (D01-D04) of the validation and test subjects as the chest IMU

Usage: /usr/bin/python3 tools/fall_prevention.py [--walkerctl build/bin/walkerctl]
       [--runs 200] [--tuning-runs 100] [--out docs/fall_prevention_results.md] [--data ../shared/data/sisfall]
       [--parts triggers,guard,accept]
"""
import argparse
import hashlib
import json
import struct
import subprocess
import sys
import time

TUNING_SEED = 1000
FRESH_INCOORDINATION_SEED = 5000
FRESH_NORMAL_SEED = 7000
VALIDATION = "SA04,SA08,SA13,SE02,SE08"
TEST = "SA03,SA09,SA16,SE07"

NO_GAP = "trigger.speed_gap_mps=0.0"
TRIGGERS = [
    ("lstm alone", ["trigger.lstm=true", "trigger.displacement_m=0.0", NO_GAP]),
    ("lag (displacement) alone", ["trigger.lstm=false", "trigger.displacement_m=0.10", NO_GAP]),
    ("speed gap alone (0.10 m/s)", ["trigger.lstm=false", "trigger.displacement_m=0.0",
                                    "trigger.speed_gap_mps=0.10"]),
    ("lean alone (0.30 rad)", ["trigger.lstm=false", "trigger.displacement_m=0.0", NO_GAP,
                               "trigger.lean_rad=0.30"]),
    ("lstm + lag (shipped)", [NO_GAP]),
    ("lstm + lag + speed gap", ["trigger.speed_gap_mps=0.10"]),
]
GUARDS = ["psr", "persistence", "blend", "decel"]


def model_line(path):
    """Which model every row used: the file's hash and what its metadata says of it."""
    blob = open(path, "rb").read()
    version = struct.unpack("<H", blob[8:10])[0]
    what = f"format {version}"
    if version == 3:
        n_weights, n_meta = struct.unpack("<II", blob[152:160])
        meta = json.loads(blob[256 + 4 * n_weights:256 + 4 * n_weights + n_meta])
        members = meta.get("members", [])
        what += (f", {len(members)} member(s) (seeds "
                 f"{', '.join(str(m['seed']) for m in members)}, epochs "
                 f"{', '.join(str(m['epoch']) for m in members)})")
    return f"{path} ({what}; sha256 {hashlib.sha256(blob).hexdigest()[:16]})"


def tiers(j):
    t = j["tiers"]
    return (f"CAUTION or higher in {j['caution_alarms']} runs ({j['false_caution_alarms']} "
            f"without an event); tracked {t['tracked_hours']:.2f} h: CAUTION "
            f"{100 * t['caution_time_fraction']:.2f} % of the time, {t['caution_entries']} "
            f"episodes; FALL_GUARD without an event {t['false_fall_guard']}")


def run(ctl, args):
    cmd = [ctl, "scenario"] + args + ["--json"]
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 1) or not p.stdout.strip():
        sys.exit(f"fall_prevention: {' '.join(cmd)} failed ({p.returncode}):\n{p.stderr}")
    j = json.loads(p.stdout)
    j["_wall_s"] = time.time() - t0
    j["_cmd"] = "build/bin/walkerctl scenario " + " ".join(args)
    print(f"  {j['_cmd']}  ({j['_wall_s']:.0f} s)", file=sys.stderr)
    return j


def sets(overrides):
    out = []
    for o in overrides:
        out += ["--set", o]
    return out


def fmt(v, spec=".3f"):
    return "–" if v is None else format(v, spec)


def base(j, key):
    return j.get("baseline", {}).get(key)


def triggers(ctl, runs):
    rows = ["| trigger (pacing off) | incoordination: prevented of tracking-only's falls | "
            "falls caused | lead before its loss of balance, median / 5th pct (s) | "
            "normal: false alarms |", "|---|---|---|---|---|"]
    for name, o in TRIGGERS:
        s = sets(o + ["pacing.enabled=false"])
        inc = run(ctl, ["incoordination", "--runs", str(runs), "--seed", str(TUNING_SEED),
                        "--baseline", "tracking"] + s)
        nor = run(ctl, ["normal", "--runs", str(runs), "--seed", str(TUNING_SEED)] + s)
        rows.append(f"| {name} | {base(inc, 'prevented_of_its_falls')} of {base(inc, 'falls')} | "
                    f"{base(inc, 'caused_falls')} | {fmt(base(inc, 'lead_median_s'))} / "
                    f"{fmt(base(inc, 'lead_p5_s'))} | {nor['false_alarms']} of {nor['runs']} |")
    return rows


def guard(ctl, runs, seed=TUNING_SEED, trigger=()):
    rows = ["| FALL_GUARD follows | prevented of tracking-only's falls | max displacement (m) | "
            "velocity RMSE in FALL_GUARD: IR / walking / following (m/s) |", "|---|---|---|---|"]
    for g in GUARDS:
        j = run(ctl, ["incoordination", "--runs", str(runs), "--seed", str(seed),
                      "--baseline", "tracking", "--set", f'supervisor.fall_guard_reference="{g}"',
                      "--set", "pacing.enabled=false"] + sets(trigger))
        rows.append(f"| {g} | {base(j, 'prevented_of_its_falls')} of {base(j, 'falls')} | "
                    f"{j['max_relative_displacement_m']:.3f} | "
                    f"{fmt(j['velocity_rmse_after_alarm'], '.4f')} / "
                    f"{fmt(j['walking_velocity_rmse_after_alarm'], '.4f')} / "
                    f"{fmt(j['following_velocity_rmse'], '.4f')} |")
    return rows


def accept(ctl, runs, data):
    rows = ["| run (fresh seeds / held-out subjects) | figures | command |", "|---|---|---|"]
    for b in ("tracking", "mpc"):
        j = run(ctl, ["incoordination", "--runs", str(runs), "--seed",
                      str(FRESH_INCOORDINATION_SEED), "--baseline", b])
        rows.append(
            f"| incoordination, psr-mpc against {b} | {b} let {base(j, 'falls')} of {j['runs']} "
            f"fall; psr-mpc prevented {base(j, 'prevented_of_its_falls')} of them and caused "
            f"{base(j, 'caused_falls')}; falls {j['falls']}; alarms {j['alarms']} "
            f"({base(j, 'leads')} before a {b} fall: lead median {fmt(base(j, 'lead_median_s'))} s,"
            f" 5th pct {fmt(base(j, 'lead_p5_s'))} s); max displacement "
            f"{j['max_relative_displacement_m']:.3f} m; velocity RMSE in FALL_GUARD "
            f"{fmt(j['velocity_rmse_after_alarm'], '.4f')} (IR) / "
            f"{fmt(j['walking_velocity_rmse_after_alarm'], '.4f')} (walking) / "
            f"{fmt(j['following_velocity_rmse'], '.4f')} (following) m/s; max |f| "
            f"{j['max_force_n']:.1f} N, cycles beyond a force limit {j['force_violations']}; "
            f"{tiers(j)} | `{j['_cmd']}` |")
    j = run(ctl, ["incoordination", "--runs", str(runs), "--seed",
                  str(FRESH_INCOORDINATION_SEED), "--baseline", "tracking", "--set",
                  "pacing.enabled=false"])
    rows.append(
        f"| incoordination, the trigger alone (pacing off) | tracking let {base(j, 'falls')} fall, "
        f"prevented {base(j, 'prevented_of_its_falls')}, caused {base(j, 'caused_falls')}; lead "
        f"median {fmt(base(j, 'lead_median_s'))} s, 5th pct {fmt(base(j, 'lead_p5_s'))} s "
        f"({base(j, 'leads')} runs) | `{j['_cmd']}` |")
    for c in ("psr-mpc", "mpc", "tracking"):
        j = run(ctl, ["normal", "--runs", str(runs), "--seed", str(FRESH_NORMAL_SEED),
                      "--controller", c])
        rows.append(f"| normal, {c} | FALL_GUARD's alarms {j['alarms']} of {j['runs']} (false "
                    f"{j['false_alarms']}); CAUTION or higher in {j['caution_alarms']}; falls "
                    f"{j['falls']}; max displacement {j['max_relative_displacement_m']:.3f} m; "
                    f"max |f| {j['max_force_n']:.1f} N; cycles beyond a force limit "
                    f"{j['force_violations']} | `{j['_cmd']}` |")
    for split, subjects in (("validation", VALIDATION), ("test", TEST)):
        rows.append(recorded_row(ctl, data, split, subjects))
    return rows


def recorded_row(ctl, data, split, subjects, extra=(), label=""):
    j = run(ctl, ["recorded", "--data", data, "--subjects", subjects, "--baseline",
                  "tracking"] + sets(extra))
    r = j["recorded"]
    ratio = (r["median_displacement_at_impact_m"] / r["baseline_median_displacement_at_impact_m"]
             if r["median_displacement_at_impact_m"] is not None and
             r["baseline_median_displacement_at_impact_m"] else None)
    return (
        f"| recorded, {split} subjects ({subjects}){label} | falls: within the support radius at "
        f"the recorded impact {r['within_support_radius_at_impact']} of {r['fall_trials']}, "
        f"median {fmt(r['median_displacement_at_impact_m'])} m (tracking-only "
        f"{fmt(r['baseline_median_displacement_at_impact_m'])} m, ratio {fmt(ratio, '.2f')});"
        f" activities: FALL_GUARD in {r['activity_trials_fall_guard']} of "
        f"{r['activity_trials']}, CAUTION in {r['activity_trials_caution']}; skipped "
        f"{j['skipped']}; velocity RMSE in FALL_GUARD "
        f"{fmt(j['velocity_rmse_after_alarm'], '.4f')} (IR) / "
        f"{fmt(j['following_velocity_rmse'], '.4f')} (following) m/s; cycles beyond a force "
        f"limit {j['force_violations']} | `{j['_cmd']}` |")


def caution(ctl, data):
    rows = ["| run | figures | command |", "|---|---|---|"]
    rows.append(recorded_row(ctl, data, "validation", VALIDATION, ["caution.lstm=false"],
                             ", CAUTION off"))
    rows.append(recorded_row(ctl, data, "validation", VALIDATION, (), ", shipped"))
    return rows


def walking(ctl, data):
    j = run(ctl, ["recorded", "--data", data, "--subjects", VALIDATION + "," + TEST, "--trials",
                  "D01,D02,D03,D04"])
    t, r = j["tiers"], j["recorded"]
    return ["| figure | value |", "|---|---|",
            f"| walking and jogging trials (D01-D04) played | {r['activity_trials']} "
            f"(skipped {j['skipped']}) |",
            f"| real walking played in TRACK (the trials themselves, not the walking before) | "
            f"{t['tracked_hours']:.3f} h |",
            f"| false FALL_GUARD | {t['false_fall_guard']} ({t['false_fall_guard_per_hour']:.2f} "
            f"per hour; trials {r['activity_trials_fall_guard']}) |",
            f"| CAUTION | {t['caution_entries']} episodes ({t['caution_entries_per_hour']:.1f} per "
            f"hour), {100 * t['caution_time_fraction']:.2f} % of the walking time; trials "
            f"{r['activity_trials_caution']} |",
            f"| command | `{j['_cmd']}` |"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--walkerctl", default="build/bin/walkerctl")
    ap.add_argument("--runs", type=int, default=200, help="acceptance runs per scenario")
    ap.add_argument("--tuning-runs", type=int, default=100, help="runs per trigger/guard variant")
    ap.add_argument("--out", default="docs/fall_prevention_results.md")
    ap.add_argument("--data", default="../shared/data/sisfall")
    ap.add_argument("--parts", default="triggers,guard,guard-fresh,accept,caution,walking")
    ap.add_argument("--model", default="config/fall_model.bin",
                    help="the model file the configuration uses (named in the output)")
    a = ap.parse_args()
    parts = a.parts.split(",")
    out = ["# Fall prevention: measured (generated by tools/fall_prevention.py; `make fall-eval`)",
           "", "Machine: the project's 2-core Debian 12 KVM guest. Everything is simulated "
           "(the in-process simulated walker); `recorded` plays real SisFall IMU recordings as "
           "the patient's chest IMU.", "", f"Model: {model_line(a.model)}.", ""]
    if "triggers" in parts:
        out += ["## Triggers, alone and combined (tuning seeds "
                f"{TUNING_SEED}-{TUNING_SEED + a.tuning_runs - 1})", ""] + \
            triggers(a.walkerctl, a.tuning_runs) + [""]
    if "guard" in parts:
        # The choice was made with the trigger of the time, the LSTM and the lag.
        out += ["## What FALL_GUARD follows (tuning seeds, pacing off, trigger lstm + lag)", ""] + \
            guard(a.walkerctl, a.tuning_runs, TUNING_SEED, [NO_GAP]) + [""]
    if "guard-fresh" in parts:
        out += ["## What FALL_GUARD follows, reported on fresh seeds "
                f"({FRESH_INCOORDINATION_SEED}-{FRESH_INCOORDINATION_SEED + a.tuning_runs - 1}, "
                "pacing off, the shipped trigger)", ""] + \
            guard(a.walkerctl, a.tuning_runs, FRESH_INCOORDINATION_SEED) + [""]
    if "accept" in parts:
        out += ["## Acceptance: the shipped configuration, fresh seeds and held-out subjects", ""] \
            + accept(a.walkerctl, a.runs, a.data) + [""]
    if "caution" in parts:
        out += ["## What CAUTION buys on the recorded falls (validation subjects)", ""] + \
            caution(a.walkerctl, a.data) + [""]
    if "walking" in parts:
        out += ["## False FALL_GUARD and CAUTION per hour of real walking (validation and test "
                "subjects, D01-D04)", ""] + walking(a.walkerctl, a.data) + [""]
    with open(a.out, "w") as f:
        f.write("\n".join(out))
    print(f"fall_prevention: wrote {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
