#!/usr/bin/env python3
"""Walk-forward PSR evaluation over simulator seeds (the figures of docs/results.md, issue 5).

For every seed: `walkerctl scenario NAME --seconds S --seed N --telemetry ...`, then
`walkerctl psr` on the three axis pairs (imu_wx/patient_meas_vx, imu_wy/patient_meas_vy,
imu_wz/patient_meas_vth), optionally restricted with --where (e.g. patient_phase=0: while the
patient walks). Prints per seed and axis the RMSE ratios at each horizon, then mean and max of
PSR/persistence, PSR/constant-velocity and PSR/AR(2) over all seeds and axes.

Usage: /usr/bin/python3 tools/psr_evaluate.py --scenario fall --seeds 11-20
           [--seconds 60] [--where patient_phase=0 ...] [--walkerctl build/bin/walkerctl]
           [--config config/walkerd.toml] [--set key=value ...] [--json]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

AXES = [("x", "imu_wx", "patient_meas_vx"), ("y", "imu_wy", "patient_meas_vy"),
        ("theta", "imu_wz", "patient_meas_vth")]


def seeds_of(text):
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="ellipse")
    ap.add_argument("--seeds", default="11-20")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--where", action="append", default=[])
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--walkerctl", default="build/bin/walkerctl")
    ap.add_argument("--config", default="config/walkerd.toml")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for seed in seeds_of(args.seeds):
            run = os.path.join(work, f"{args.scenario}_{seed}.csv")
            subprocess.run([args.walkerctl, "scenario", args.scenario, "--config", args.config,
                            "--seconds", str(args.seconds), "--seed", str(seed),
                            "--telemetry", run], check=True, stdout=subprocess.DEVNULL)
            for axis, x, y in AXES:
                cmd = [args.walkerctl, "psr", "--csv", run, "--x", x, "--y", y, "--rate", "100",
                       "--config", args.config, "--json"]
                for w in args.where:
                    cmd += ["--where", w]
                for s in args.overrides:
                    cmd += ["--set", s]
                out = subprocess.run(cmd, capture_output=True, text=True)
                if out.returncode != 0:
                    sys.exit(f"seed {seed} axis {axis}: {out.stderr.strip()}")
                j = json.loads(out.stdout)
                rows.append({"seed": seed, "axis": axis, "tau_samples": j["tau_samples"],
                             "k": j["k"], "horizons": j["horizons"]})
    summary = {}
    for r in rows:
        for h in r["horizons"]:
            e = h["rmse"]
            s = summary.setdefault(f"{h['h_s']:.2f}", {"psr/persistence": [], "psr/cv": [],
                                                       "psr/ar2": []})
            s["psr/persistence"].append(e["psr"] / e["persistence"])
            s["psr/cv"].append(e["psr"] / e["constant_velocity"])
            s["psr/ar2"].append(e["psr"] / e["ar2"])
    table = {h: {k: {"mean": sum(v) / len(v), "max": max(v)} for k, v in s.items()}
             for h, s in summary.items()}
    if args.json:
        print(json.dumps({"scenario": args.scenario, "seeds": args.seeds, "where": args.where,
                          "runs": rows, "summary": table}))
        return 0
    print(f"{args.scenario}, seeds {args.seeds}, {args.seconds:g} s"
          + (f", scored where {' and '.join(args.where)}" if args.where else ""))
    for r in rows:
        last = r["horizons"][-1]["rmse"]
        print(f"  seed {r['seed']:3d} {r['axis']:5s} tau {r['tau_samples']:3d} k {r['k']}: "
              f"0.3 s RMSE psr {last['psr']:.4f} persistence {last['persistence']:.4f} "
              f"cv {last['constant_velocity']:.4f} ar2 {last['ar2']:.4f} "
              f"(psr/persistence {last['psr'] / last['persistence']:.3f})")
    for h, s in table.items():
        print(f"  h = {h} s: " + ", ".join(f"{k} mean {v['mean']:.3f} max {v['max']:.3f}"
                                          for k, v in s.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
